"""Which code made a result: the package version and the git commit, for summary.json and every
checkpoint (a validation figure must name the commit it comes from).

The commit is read from the git work tree the package is imported from (an editable install or a
checkout on PYTHONPATH); a wheel built from a checkout carries the commit of its build in
`_build_commit.txt` (written by setup.py). A tree with uncommitted changes is marked dirty."""
import subprocess
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .version import VERSION

#: the file setup.py writes into a built package
BUILD_COMMIT_FILE = "_build_commit.txt"
#: git gets this long to answer (a network file system may be slow; the run must not hang)
GIT_TIMEOUT_SECONDS = 5.0


def _git(args: list[str], where: Path) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(where), *args], capture_output=True, text=True,
                              timeout=GIT_TIMEOUT_SECONDS, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _work_tree_commit(package_dir: Path) -> str | None:
    """HEAD of the work tree that tracks package_dir, with '-dirty' where tracked files
    changed."""
    # the package's own files must be tracked there: a site-packages inside some other
    # checkout (a virtual environment in a project) is not that project's code
    if _git(["ls-files", "--error-unmatch", "__init__.py"], package_dir) is None:
        return None
    head = _git(["rev-parse", "HEAD"], package_dir)
    if head is None:
        return None
    changed = _git(["status", "--porcelain", "--untracked-files=no"], package_dir)
    return head + ("-dirty" if changed else "")


@lru_cache(maxsize=1)
def code_commit() -> str:
    """The commit of the running code, or 'unknown' where neither source tells it."""
    package_dir = Path(__file__).resolve().parent
    commit = _work_tree_commit(package_dir)
    if commit is not None:
        return commit
    built = resources.files("sphdem") / BUILD_COMMIT_FILE
    if built.is_file():
        text = built.read_text().strip()
        if text:
            return text
    return "unknown"


def provenance() -> dict:
    """{'version': package version, 'commit': git commit (see code_commit)}."""
    return {"version": VERSION, "commit": code_commit()}
