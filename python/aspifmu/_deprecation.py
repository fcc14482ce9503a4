"""Old spellings kept working after a rename: they resolve to the new name and warn
(DeprecationWarning), so code written against an older aspifmu keeps running while it is
updated."""

from __future__ import annotations

import functools
import importlib
import sys
import types
import warnings

__all__ = ["MovedModule", "alias_module", "renamed_keyword"]


class MovedModule(types.ModuleType):
    """The old dotted name of a renamed module: each attribute access warns and forwards to
    the module's new name.

    Registered in sys.modules (by `alias_module`) rather than kept as a file, so that
    importing it never rebinds the package attribute of the same name (``aspifmu.identify``
    stays the function when the old module spelling ``aspifmu.identify`` is imported).
    """

    def __init__(self, old: str, new: str):
        super().__init__(old, f"Deprecated name of the module {new}.")
        self._new_name = new

    def __getattr__(self, name):
        if name.startswith("__"):  # import machinery probing (__path__, __file__, ...)
            raise AttributeError(name)
        warnings.warn(f"the module {self.__name__} is deprecated; use {self._new_name}",
                      DeprecationWarning, stacklevel=2)
        return getattr(importlib.import_module(self._new_name), name)

    def __dir__(self):
        return dir(importlib.import_module(self._new_name))


def alias_module(old: str, new: str) -> MovedModule:
    """Make ``import old`` / ``from old import name`` resolve to module `new`, warning."""
    return sys.modules.setdefault(old, MovedModule(old, new))


def renamed_keyword(old: str, new: str):
    """Decorator: the function accepts keyword `old` as a deprecated spelling of `new`."""
    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            if old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{func.__name__}(): got both {old}= and {new}=; "
                                    f"pass {new}= only")
                warnings.warn(f"{func.__name__}(): the keyword {old}= is deprecated; "
                              f"use {new}=", DeprecationWarning, stacklevel=2)
                kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)
        return wrapper
    return decorate
