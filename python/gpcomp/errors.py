"""The exceptions gpcomp raises: one class per error kind of the C++ engine.

Every class derives from :class:`gpcomp.errors.Error` and from the built-in exception a Python
user would expect (``ValueError`` for bad data or options, ``FileNotFoundError`` for a missing
file, ``OSError`` for a file that cannot be written, ``ArithmeticError`` for a factorisation that
failed). ``code`` is the exit status the command-line tools give for the same failure and
``kind`` its stable name (``gpcomp::error_code_name``), so that a script can tell failures apart
in both languages.
"""


class Error(Exception):
    """Base class of every gpcomp error."""

    code = 1
    kind = "error"


class UsageError(Error, ValueError):
    code, kind = 2, "usage"


class MissingFileError(Error, FileNotFoundError):
    code, kind = 3, "file_not_found"


class EmptyFileError(Error, ValueError):
    code, kind = 4, "empty_file"


class BadHeaderError(Error, ValueError):
    code, kind = 5, "bad_header"


class MissingColumnError(Error, KeyError):
    code, kind = 6, "missing_column"

    def __str__(self):  # KeyError would quote the message
        return Exception.__str__(self)


class RaggedRowError(Error, ValueError):
    code, kind = 7, "ragged_row"


class NotANumberError(Error, ValueError):
    code, kind = 8, "not_a_number"


class NonFiniteError(Error, ValueError):
    code, kind = 9, "non_finite"


class TooFewRowsError(Error, ValueError):
    code, kind = 10, "too_few_rows"


class BadKernelSpecError(Error, ValueError):
    code, kind = 11, "bad_kernel_spec"


class BadParameterError(Error, ValueError):
    code, kind = 12, "bad_parameter"


class NumericalError(Error, ArithmeticError):
    code, kind = 13, "numerical"


class BadModelError(Error, ValueError):
    code, kind = 14, "bad_model"


class OutputError(Error, OSError):
    code, kind = 15, "io"


class BadTimeError(Error, ValueError):
    code, kind = 16, "bad_time"


class BadLogError(Error, ValueError):
    code, kind = 17, "bad_log"


class UnexplainedTorqueError(Error, ValueError):
    code, kind = 18, "unexplained"


_BY_CODE = {cls.code: cls for cls in Error.__subclasses__()}  # tests check it against gpcomp::ErrorCode


def class_for_code(code):
    """The exception class of a gpcomp::ErrorCode value (the C++ module calls this)."""
    return _BY_CODE.get(code, Error)


__all__ = ["Error", "class_for_code"] + sorted(cls.__name__ for cls in _BY_CODE.values())
