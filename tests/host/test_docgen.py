"""docs/profile.md is generated from firmware/profiles.py and must not go stale."""

from host.tools import docgen


def test_profile_doc_is_current():
    with open(docgen.TARGET, encoding="utf-8") as f:
        assert f.read() == docgen.render(), "run: python -m host.tools.docgen"


def test_every_field_is_documented():
    import profiles as fw_profile
    text = docgen.render()
    for name, lo, hi, _ in fw_profile.FIELDS:
        assert f"`{name}`" in text and f"{lo} … {hi}" in text


def test_register_doc_is_current():
    with open(docgen.REG_TARGET, encoding="utf-8") as f:
        assert f.read() == docgen.render_registers(), "run: python -m host.tools.docgen"


def test_every_register_and_command_is_documented():
    import regmap as R
    text = docgen.render_registers()
    for name, *_ in R.INPUTS + R.HOLDINGS + R.AFTER_AXES:
        assert f"`{name}`" in text
    for code, name, _layout, _ in R.COMMANDS:
        assert f"| {code} | `{name}` |" in text


def test_lx200_doc_is_current():
    with open(docgen.LX200_TARGET, encoding="utf-8") as f:
        assert f.read() == docgen.render_lx200(), "run: python -m host.tools.docgen"


def test_every_lx200_command_is_documented():
    from host.lx200 import session as lx200
    text = docgen.render_lx200()
    for c in lx200.COMMANDS:
        assert (f"`:{c.name}…#`" if c.takes_arg else f"`:{c.name}#`") in text
