"""A TOML configuration file for the command-line programs: the same settings as their options.

Every key is an option's long name without the dashes (``lx200-port``, ``lat``), in any section
(``[link]``, ``[site]``, ``[limits]``, ``[alpaca]``, ``[lx200]``, ... group them for the reader;
the section's name is not part of the key).  A value goes through the option's own type and
choices, so a wrong value is refused with the option's words; an unknown key is refused with the
keys allowed.  Options given on the command line override the file.  docs/install.md has an
example.
"""

from __future__ import annotations

import argparse
import tomllib


def apply(ap: argparse.ArgumentParser, path: str) -> None:
    """Load path and set its values as the parser's defaults (the command line still wins)."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        ap.error(f"--config {path}: {e.strerror or e}")
    except tomllib.TOMLDecodeError as e:
        ap.error(f"--config {path}: not valid TOML ({e})")
    actions = {a.option_strings[0].lstrip("-"): a for a in ap._actions
               if a.option_strings and a.option_strings[0].startswith("--") and a.dest not in ("help", "config")}
    defaults = {}

    def take(key: str, value, where: str) -> None:
        a = actions.get(key)
        if a is None:
            ap.error(f"--config {path}: unknown key {where}{key!r}; allowed: {', '.join(sorted(actions))}")
        if a.nargs == 0 and isinstance(a.const, bool):          # store_true / store_false
            if not isinstance(value, bool):
                ap.error(f"--config {path}: {where}{key} must be true or false, got {value!r}")
            defaults[a.dest] = value if a.const else not value
            return
        if a.nargs not in (None, "?"):
            values = value if isinstance(value, list) else [value]
            conv = [a.type(str(v)) if a.type else v for v in values]
        else:
            if isinstance(value, (dict, list)):
                ap.error(f"--config {path}: {where}{key} takes one value, got {value!r}")
            try:
                conv = a.type(str(value)) if a.type else str(value)
            except (TypeError, ValueError, argparse.ArgumentTypeError):
                ap.error(
                    f"--config {path}: {where}{key} = {value!r} is not a valid {getattr(a.type, '__name__', 'value')}"
                )
        if a.choices is not None and conv not in a.choices:
            ap.error(f"--config {path}: {where}{key} = {value!r}; allowed: {', '.join(map(str, a.choices))}")
        defaults[a.dest] = conv

    for k, v in data.items():
        if isinstance(v, dict):
            for k2, v2 in v.items():
                take(k2, v2, f"[{k}] ")
        else:
            take(k, v, "")
    ap.set_defaults(**defaults)


def parse(ap: argparse.ArgumentParser, argv=None) -> argparse.Namespace:
    """Parse with an optional --config FILE applied first."""
    ap.add_argument("--config", metavar="FILE", help="a TOML file of these options (docs/install.md); the "
                                                      "command line overrides it")
    pre, _ = ap.parse_known_args(argv)
    if pre.config:
        apply(ap, pre.config)
    return ap.parse_args(argv)
