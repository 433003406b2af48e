"""The exceptions of auxlayer. Their messages are the library's, as the CLI prints them."""

from __future__ import annotations

from typing import Any, Optional


class AuxlayerError(Exception):
    """Base class of auxlayer's errors."""


class ScenarioError(AuxlayerError, ValueError):
    """A scenario key is missing, unknown, or has a bad value.

    Attributes:
        key: the dotted scenario key (``"trigger.c1"``), or ``None`` when the input
            cannot be read at all (not TOML, a bad override).
        value: the offending value as written, where known.
        expected: what the key accepts, where known.
    """

    def __init__(
        self,
        message: str,
        key: Optional[str] = None,
        value: Optional[str] = None,
        expected: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.key = key
        self.value = value
        self.expected = expected

    def __reduce__(self) -> Any:
        return (type(self), (str(self), self.key, self.value, self.expected))


class DesignError(AuxlayerError, ValueError):
    """The design fails a hard requirement: a matrix is not Hurwitz, singular or not
    positive, or Lemma 1 (``K^T P_x = P_z G``) does not hold."""


class GuardError(AuxlayerError, RuntimeError):
    """A run stopped early by a numerical guard (divergence, Zeno, too many events),
    raised by ``Scenario.run(raise_on_guard=True)``; ``.result`` holds what was computed
    up to that point (the CLI's exit status 3)."""

    def __init__(self, message: str, result: Any = None) -> None:
        super().__init__(message)
        self.result = result

    def __reduce__(self) -> Any:
        return (type(self), (str(self), None))
