"""Findings of the second hostile-input pass over ``spacearm derive``'s outputs.

``--out for.m`` (``end.m``, ``function.m``, any MATLAB/Octave keyword) or a name longer than
Octave's ``namelengthmax`` (63) wrote a function file that Octave cannot load (``parse error
near line 1``; a long name is cut and no longer the file's); ``_x.m`` and ``é.m`` passed
Python's ``isidentifier`` though Octave's names are an ASCII letter, then letters, digits, ``_``.
"""

from __future__ import annotations

import pytest

from spacearm_pin.cli import main


@pytest.mark.parametrize(
    ("name", "fragment"),
    [("for.m", "'for' cannot name a MATLAB function"), ("end.m", "'end' cannot name"),
     ("endfunction.m", "'endfunction' cannot name"), ("a" * 64 + ".m", "MATLAB_NAME_LENGTH = 63"),
     ("_x.m", "must be an identifier"), ("é.m", "must be an identifier")],
)  # fmt: skip
def test_a_matlab_file_name_octave_cannot_call_is_refused_before_any_work(tmp_path, capsys, name, fragment):
    capsys.readouterr()
    assert main(["derive", "--out", str(tmp_path / name)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("spacearm: error: --out ") and fragment in err, err
    assert list(tmp_path.iterdir()) == []
