"""Build of formcheck's compiled core: the guided detector's inner loops and the row-by-row JPEG
decoder (Cython).

Everything else about the package is in pyproject.toml. ``pip install .`` (or ``-e .``) compiles
the extensions with the machine's C compiler; the NumPy forms the kernels replaced are the test
oracles. The JPEG decoder links the machine's libjpeg-turbo and is built where its header
``jpeglib.h`` is found (Debian: ``libjpeg62-turbo-dev``, which ``make install`` installs when it
is missing); without it, JPEG images decode whole before they are measured
(:mod:`formcheck.files.inputs`), with the same results.
"""

import os
from pathlib import Path

from Cython.Build import cythonize
from setuptools import Extension, setup


def _has_header(name: str) -> bool:
    dirs = ["/usr/include", "/usr/local/include"]
    for var in ("CPATH", "C_INCLUDE_PATH"):
        dirs += [d for d in os.environ.get(var, "").split(os.pathsep) if d]
    return any((Path(d) / name).is_file() for d in dirs)


extensions = [
    Extension(
        "formcheck.detect._kernels",
        ["src/formcheck/detect/_kernels.pyx"],
        # no fused multiply-adds: the kernels round as the NumPy they replaced does
        extra_compile_args=["-O2", "-ffp-contract=off"],
    )
]
if _has_header("jpeglib.h"):
    extensions.append(
        Extension(
            "formcheck.imaging._jpegrows",
            ["src/formcheck/imaging/_jpegrows.pyx"],
            libraries=["jpeg"],
            extra_compile_args=["-O2"],
        )
    )

setup(ext_modules=cythonize(extensions, compiler_directives={"language_level": "3"}))
