"""Saving a program (issue 25): what is saved reads back the same, and a file that could not
be read back is never written."""

import pytest

from rhino.files import TEXT_FILE_MAX_BYTES
from rhino.tasks.program import (
    Program,
    ProgramError,
    Step,
    load_program,
    program_to_toml,
    save_program,
)


@pytest.mark.parametrize("name", ["esc\x1b]2;PWNED\x07", "[/] [@click=app.quit]q", 'quote " back\\slash', "del\x7f nul\x00",
                                  "line\nbreak\ttab", "é 😀"])
def test_a_program_with_any_name_saves_as_toml_that_reads_back_the_same(tmp_path, name):
    program = Program(name, (Step.move({"B": 1, "F": -5}), Step.grip(), Step.soft_home()))
    path = tmp_path / "p.toml"
    save_program(program, path)
    assert load_program(path) == program


def test_a_program_too_large_to_read_back_is_refused_and_the_old_file_is_kept(tmp_path):
    path = tmp_path / "p.toml"
    save_program(Program("small", (Step.grip(),)), path)
    before = path.read_bytes()
    huge = Program("huge", (Step.move(dict.fromkeys("BCDEF", 12345)),) * (TEXT_FILE_MAX_BYTES // 40))
    assert len(program_to_toml(huge).encode()) > TEXT_FILE_MAX_BYTES
    with pytest.raises(ProgramError, match="more than the 4 MiB a file of it may be .*nothing was written"):
        save_program(huge, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]  # no temporary left


def test_a_steps_words_and_file_text_are_made_once_and_equal_steps_stay_equal():
    a, b = Step.move({"B": 1}), Step.move({"B": 1})
    assert a.describe() == "move B=1" and a.describe() is a.describe()
    assert a == b and hash(a) == hash(b)  # the cache is no field
    assert a.toml_text == '\n[[step]]\nkind = "move"\ncounts = { B = 1 }'
