"""The INDI wire (host/indi/wire.py): a client's stream cut into elements, and what INDI never sends
refused before it is parsed."""

import pytest

from host.indi.wire import MAX_ELEMENT_BYTES, ProtocolError, Reader, element


def test_elements_come_out_whole_however_the_stream_is_cut():
    stream = (b"<getProperties version='1.7'/>"
              b"<newNumberVector device='skyaxis' name='EQUATORIAL_EOD_COORD'>"
              b"<oneNumber name='RA'>12:30:00</oneNumber><oneNumber name='DEC'>-5.5</oneNumber>"
              b"</newNumberVector>\n<newSwitchVector device='skyaxis' name='TELESCOPE_PARK'>"
              b"<oneSwitch name='PARK'>On</oneSwitch></newSwitchVector>")
    for cut in (1, 3, 7, 64, len(stream)):
        r = Reader()
        out = []
        for i in range(0, len(stream), cut):
            out += r.feed(stream[i:i + cut])
        assert [e.tag for e in out] == ["getProperties", "newNumberVector", "newSwitchVector"], cut
        assert [(o.get("name"), o.text) for o in out[1]] == [("RA", "12:30:00"), ("DEC", "-5.5")]


@pytest.mark.parametrize("bad,why", [
    (b"<!DOCTYPE x [<!ENTITY a 'aaaa'>]><getProperties/>", "DTD"),
    (b"<getProperties/><!ENTITY", "DTD"),
    (b"<?xml version='1.0'?><getProperties/>", "processing instruction"),
    (b"<a><b><c><d>deep</d></c></b></a>", "nested"),
    (b"<getProperties></nope>", "well-formed"),
    (b"<newTextVector device='x' name='y'><oneText name='z'>" + b"A" * (MAX_ELEMENT_BYTES + 10), "larger"),
])
def test_what_indi_never_sends_is_refused(bad, why):
    r = Reader()
    with pytest.raises(ProtocolError, match=why):
        for i in range(0, len(bad), 4096):
            r.feed(bad[i:i + 4096])


def test_an_entity_split_across_two_chunks_is_still_seen():
    r = Reader()
    r.feed(b"<getProperties/><")
    with pytest.raises(ProtocolError, match="DTD"):
        r.feed(b"!ENTITY x 'y'>")


def test_written_elements_escape_their_text_and_attributes():
    assert element("message", {"device": "a\"b", "message": "<&>"}) == \
        '<message device=\'a"b\' message="&lt;&amp;&gt;"/>'
    assert element("oneText", {"name": "t"}, text="x < y & z") == '<oneText name="t">x &lt; y &amp; z</oneText>'
