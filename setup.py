"""Build of formcheck's compiled core (the guided detector's inner loops, Cython).

Everything else about the package is in pyproject.toml. ``pip install .`` (or ``-e .``) compiles
the extension with the machine's C compiler; the NumPy forms it replaced are the test oracles.
"""

from Cython.Build import cythonize
from setuptools import Extension, setup

extensions = [
    Extension(
        "formcheck.detect._kernels",
        ["src/formcheck/detect/_kernels.pyx"],
        # no fused multiply-adds: the kernels round as the NumPy they replaced does
        extra_compile_args=["-O2", "-ffp-contract=off"],
    )
]

setup(ext_modules=cythonize(extensions, compiler_directives={"language_level": "3"}))
