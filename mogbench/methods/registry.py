"""Every method the harness can run, by command-line name. Adding a method is
one module defining ``SPEC`` and one line here. A method outside mogbench can
be named ``package.module:ATTR`` (a ``MethodSpec``) without registering it."""

from __future__ import annotations

import importlib

from mogbench.errors import ConfigError
from mogbench.methods.base import MethodSpec

# name -> module defining SPEC, in Table II's row order.
METHOD_MODULES: dict[str, str] = {
    "sog": "mogbench.methods.sog",
    "randnet": "mogbench.methods.randnet",
    "frictionless-mog": "mogbench.methods.frictionless_mog",
    "frictionless-mognet": "mogbench.methods.frictionless_mognet",
    "mognet": "mogbench.methods.mognet",
}
# Count-aware methods (the MOGB protocols, docs/protocols.md): not in Table II, so not in 'all'.
COUNT_METHOD_MODULES: dict[str, str] = {
    "mognet-count": "mogbench.methods.mognet_count",
    "at-count": "mogbench.methods.at_count",
}
# Beyond the paper (issue 13): run by name, not in 'all' (Table II's rows stay the paper's).
BEYOND_METHOD_MODULES: dict[str, str] = {
    "mognet-plus": "mogbench.methods.mognet_plus",
    "mognet-plus-groups": "mogbench.methods.mognet_plus_groups",
}


def method_names() -> tuple[str, ...]:
    return tuple(METHOD_MODULES)


def get_method(name: str) -> MethodSpec:
    if ":" in name:
        module, _, attr = name.partition(":")
        try:
            spec = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ConfigError(f"method {name!r}: cannot import {attr!r} from {module!r} ({e})") from None
        if not isinstance(spec, MethodSpec):
            raise ConfigError(f"method {name!r} is not a MethodSpec")
        return spec
    module = METHOD_MODULES.get(name) or COUNT_METHOD_MODULES.get(name) or BEYOND_METHOD_MODULES.get(name)
    if module is None:
        known = [*METHOD_MODULES, *COUNT_METHOD_MODULES, *BEYOND_METHOD_MODULES]
        raise ConfigError(f"unknown method {name!r}; choose from: {', '.join(known)}"
                          " (or 'all')")
    spec = importlib.import_module(module).SPEC
    assert spec.name == name, f"{module}.SPEC is named {spec.name!r}, registered as {name!r}"
    return spec


def resolve_methods(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """``all``, one name, a comma-separated list, or a list of names."""
    items = text.split(",") if isinstance(text, str) else list(text)
    names: list[str] = []
    for item in (s.strip() for s in items):
        if not item:
            continue
        for n in method_names() if item == "all" else (item,):
            get_method(n)
            if n not in names:
                names.append(n)
    if not names:
        raise ConfigError("no method given; choose from: " + ", ".join(METHOD_MODULES) + " (or 'all')")
    return tuple(names)
