"""Writes the commit of the checkout a wheel is built from into the package
(sphdem/_build_commit.txt), so that an installed sphdem names its commit in summary.json and in
its checkpoints (sphdem/provenance.py). Everything else is in pyproject.toml."""
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


def _checkout_commit() -> str:
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        changed = subprocess.run(["git", "-C", str(here), "status", "--porcelain",
                                  "--untracked-files=no"], capture_output=True, text=True,
                                 timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    return head + ("-dirty" if changed else "")


class BuildWithCommit(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "sphdem" / "_build_commit.txt"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(_checkout_commit() + "\n")


setup(cmdclass={"build_py": BuildWithCommit})
