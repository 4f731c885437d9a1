"""The TOML writer: what `tomllib` reads, `dumps` writes as text that reads back equal."""

from __future__ import annotations

import datetime
import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from asimov_cli.access import toml_text

text = st.text(st.characters(exclude_categories=("Cs",)))
offsets = st.integers(-23 * 60 - 59, 23 * 60 + 59).map(
    lambda minutes: datetime.timezone(datetime.timedelta(minutes=minutes))
)
scalars = st.one_of(
    text,
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=False),
    st.booleans(),
    st.dates(),
    st.times(),
    st.datetimes(),
    st.datetimes(timezones=offsets),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(text, inner, max_size=4),
    max_leaves=20,
)
documents = st.dictionaries(text, values, max_size=6)


@given(documents)
def test_every_document_reads_back_equal(document: dict[str, object]) -> None:
    assert tomllib.loads(toml_text.dumps(document)) == document


def test_tables_become_sections_and_lists_of_tables_double_brackets() -> None:
    document = {
        "default": "lab",
        "robots": {"lab": {"mode": "udp", "limits": {"vx": 0.3}}, "a.b": {}},
        "runs": [{"n": 1}, {"n": 2, "at": {"x": [1, {"y": 2}]}}],
    }
    assert toml_text.dumps(document) == (
        'default = "lab"\n'
        "\n[robots.lab]\n"
        'mode = "udp"\n'
        "\n[robots.lab.limits]\n"
        "vx = 0.3\n"
        '\n[robots."a.b"]\n'
        "\n[[runs]]\n"
        "n = 1\n"
        "\n[[runs]]\n"
        "n = 2\n"
        "\n[runs.at]\n"
        "x = [1, { y = 2 }]\n"
    )


def test_strings_escape_quotes_backslashes_and_controls() -> None:
    assert toml_text.quote('a"b\\c\n\t\x00\x7f\x9bé') == '"a\\"b\\\\c\\n\\t\\u0000\\u007F\x9bé"'


@pytest.mark.parametrize("bad", [None, {1, 2}, b"bytes", "\udcff"])
def test_a_value_toml_has_no_form_for_is_a_type_error(bad: object) -> None:
    with pytest.raises(toml_text.TomlTypeError):
        toml_text.dumps({"k": bad})
