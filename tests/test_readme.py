"""The README is true of the code on a fresh clone: at most 200 lines, its install and
test commands are the ones CI runs, and the main job prints what the README shows (the
test runs the README's command once and compares every line)."""

import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _bash_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, re.S)]


def test_the_readme_is_short():
    assert len(README.splitlines()) <= 200


def test_ci_runs_the_readme_install_and_test_commands():
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    install, main_job, tests = _bash_blocks(README)[:3]
    assert install.startswith("python3 -m venv .venv") and install in ci
    assert tests == ".venv/bin/python -m pytest" and tests in ci
    assert main_job.startswith(".venv/bin/dualrotor run studies/default.toml")


def test_the_main_job_prints_what_the_readme_shows(tmp_path):
    shown = re.search(r"<!-- main-job-output.*?-->\n```text\n(.*?)```", README, re.S).group(1).splitlines()
    main_job = _bash_blocks(README)[1].split()
    assert main_job[:2] == [".venv/bin/dualrotor", "run"] and main_job[2] == "studies/default.toml"
    # the README's command, run from a fresh folder with this checkout's package
    argv = [sys.executable, "-m", "dualrotor_jax", "run", str(ROOT / main_job[2]), *main_job[3:]]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    result = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    printed = result.stdout.splitlines()
    assert printed[0] == f"wrote {tmp_path / 'defaults.h5'}" and shown[0] == "wrote /path/to/defaults.h5"
    assert printed[1:] == shown[1:]
    assert (tmp_path / "defaults.h5").is_file() and list((tmp_path / "figures").glob("*.png"))
