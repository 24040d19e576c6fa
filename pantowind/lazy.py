"""Package faces whose public names are imported on first use (PEP 562).

Reading an input file needs only the readers and their settings; the numerical kernels behind a
package (numba, scipy, matplotlib) load when a name that needs them is first used.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def lazy_face(package: str, sources: Mapping[str, str | tuple[str, str]],
              public: Sequence[str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the package ``package`` (its ``__name__``).

    ``sources`` maps a public name to ``(".submodule", "name there")``, or to ``"submodule"``
    when the name is the same there. The first use imports the submodule and keeps the value in
    the package's namespace, so later uses cost a dict look-up."""
    namespace = sys.modules[package].__dict__

    def __getattr__(name: str) -> Any:
        source = sources.get(name)
        if source is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = (f".{source}", name) if isinstance(source, str) else source
        value = getattr(importlib.import_module(module, package), attr)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(public))

    return __getattr__, __dir__
