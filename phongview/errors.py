"""The error types a user can cause. Front ends print ``str(error)`` as one line."""

from __future__ import annotations


class PhongviewError(Exception):
    """Base of every error phongview reports to a user as one line."""


class SceneError(PhongviewError, ValueError):
    """A scene file or scene value is invalid; the message names the key and the value."""


class MeshError(PhongviewError):
    """A mesh file is missing, unreadable, or holds no renderable triangles."""


class UsageError(PhongviewError):
    """Flags that contradict each other, found after parsing: exit 2, as argparse's are."""


class ContextError(PhongviewError):
    """No OpenGL 3.3 context could be made."""


def first_line(exc: BaseException) -> str:
    """An exception's message cut to its first line (its type's name if it has none), for
    one-line reports of errors raised by libraries."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
