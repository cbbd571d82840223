"""Exceptions raised by formcheck.

Every error that a user can cause derives from :class:`FormcheckError`. The core raises
them; only the command-line interface turns them into a one-line message and an exit code
(see ``docs/formats.md``, "Exit codes").
"""

from __future__ import annotations

__all__ = [
    "FormcheckError",
    "InputError",
    "ImageError",
    "DesignError",
    "CameraError",
    "ToleranceError",
    "MarkersError",
    "CalibrationError",
    "OutputExistsError",
    "StationError",
    "SceneError",
]


class FormcheckError(Exception):
    """Base of every error formcheck raises on purpose (the CLI shows its message as one line and
    exits with code 2: :mod:`formcheck.cli.exits`)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:  # one line, always
        return " ".join(self.message.split())


class InputError(FormcheckError):
    """Bad input or usage: a file that is missing, unreadable or inconsistent."""


class ImageError(InputError):
    """The image cannot be read, is empty, or does not fit the camera file."""


class DesignError(InputError):
    """The design file is malformed (the message names the field)."""


class CameraError(InputError):
    """The camera file is malformed or does not fit the image."""


class ToleranceError(InputError):
    """The tolerance file is malformed."""


class MarkersError(InputError):
    """The markers file is malformed or names an unknown dictionary."""


class CalibrationError(InputError):
    """Calibration or registration cannot be done with the given images."""


class OutputExistsError(InputError):
    """An output would overwrite a file the user already has (use --force) or an input."""


class StationError(InputError):
    """The station (:mod:`formcheck.station`) refuses a request or an option: a bad database URL, an
    upload that is too large or not an image, a wrong token, a path outside the data folder, ..."""


class SceneError(InputError, ValueError):
    """A synthetic scene cannot be made as asked (:mod:`formcheck.synth`): deviations that do not fit
    the design, or a layout the renderer cannot draw (an opening outside its outline as built,
    elements whose profiles overlap). Also a ValueError, as these were before it existed."""
