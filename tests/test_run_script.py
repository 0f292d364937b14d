"""scenegen.errors.run_script, the bench scripts' entry: a UserError is one sentence on stderr and exit status 2."""

import pytest

from scenegen.errors import UserError, run_script


def test_a_user_error_is_one_sentence_and_status_2(capsys):
    def main():
        raise UserError("--plan nowhere.toml does not exist; name a plan file")

    with pytest.raises(SystemExit) as stop:
        run_script(main)
    assert stop.value.code == 2
    assert capsys.readouterr().err == "error: --plan nowhere.toml does not exist; name a plan file\n"


def test_main_s_return_value_is_the_exit_status():
    for returned, status in ((None, 0), (0, 0), (3, 3)):
        with pytest.raises(SystemExit) as stop:
            run_script(lambda: returned)
        assert stop.value.code == status
