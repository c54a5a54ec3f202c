"""Docs that run: every code snippet of every README in the repository is executed here, in a temporary
directory (so nothing lands in the checkout), and what the snippets write is ignored by git.

- ```python blocks run as they are, each in a fresh interpreter, with the working directory a temporary copy of
  the repository's `models/` (the snippets load `models/panda_arm7.urdf` as a user in the checkout does).
- ```bash blocks: every command runs, except the few that are too long for the suite (listed in HELP_ONLY),
  whose `--help` must exist and name every option and word of the snippet. `cargo run --release --example X`
  runs the dev build of X that `cargo test` made (`cargo build --examples` finds it, without a second build of
  the release profile); `pip install` is checked against the package's extras (scripts/test.sh installs it);
  `bash scripts/test.sh` is the suite itself (parsed with `bash -n`). `dask scheduler` and `dask worker` (the
  cluster of `report --scale full`) are long-running services: their `--help` must name every option used.
  `cmake` commands are checked, not run (scripts/test-cpp.sh builds and tests the same projects): the source
  directory has a CMakeLists.txt, `--build`/`--install` name a directory configured before, and a program
  run from that build directory is a target of its CMakeLists.txt.
- ```rust blocks are doctests of the root crate (src/lib.rs includes each README with them; `cargo test` runs
  them): checked here to be included.
- ```c and ```cpp fragments: every `taskspace_*` function, `TASKSPACE_*` constant and `Taskspace*` type they
  use is declared in the C header (crates/capi/include/taskspace.h) or the C++ wrapper.
- ```text blocks are output, not code. Any other language fails: give it a runner here.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

#: Commands too long for the test suite (minutes, or a table under `contact` with rapier): their help is checked.
HELP_ONLY = (
    ("python", "-m", "taskspace", "report"),
    ("python", "-m", "taskspace", "tune"),
    ("cargo", "run", "--example", "obstacle"),
    ("cargo", "run", "--example", "identify"),
)

FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[A-Za-z0-9_+-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.M | re.S)


def readmes() -> list:
    """Every README.md of the repository (tracked or not, outside target/ and virtual environments)."""
    skip = {"target", ".venv", ".venv-bench", ".git", "node_modules"}
    found = []
    for path in sorted(ROOT.rglob("README.md")):
        parts = path.relative_to(ROOT).parts
        if not any(p in skip or p.startswith(".") for p in parts[:-1]):
            found.append(path)
    return found


def snippets(language=None) -> list:
    """(README, line number, language, code) of every fenced block."""
    out = []
    for path in readmes():
        text = path.read_text()
        for m in FENCE.finditer(text):
            indent = len(m.group("indent"))
            body = "\n".join(line[indent:] for line in m.group("body").splitlines())
            line = text.count("\n", 0, m.start()) + 1
            lang = {"sh": "bash", "shell": "bash", "console": "text", "": "unlabelled"}.get(m.group("lang"), m.group("lang"))
            if language is None or lang == language:
                out.append((path.relative_to(ROOT), line, lang, body))
    return out


def snippet_id(s):
    return f"{s[0]}:{s[1]}"


@pytest.fixture
def workdir(tmp_path):
    """A temporary working directory with a copy of the repository's models."""
    shutil.copytree(ROOT / "models", tmp_path / "models")
    before = set(tmp_path.rglob("*"))
    yield tmp_path
    check_ignored(tmp_path, before)


def check_ignored(workdir: Path, before: set) -> None:
    """Every file a snippet wrote would be ignored by git at the same place in the checkout."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return
    written = sorted(p.relative_to(workdir) for p in set(workdir.rglob("*")) - before if p.is_file())
    if not written:
        return
    done = subprocess.run(
        ["git", "check-ignore", "--no-index", "--stdin"], cwd=ROOT, input="\n".join(map(str, written)) + "\n",
        capture_output=True, text=True,
    )
    ignored = set(done.stdout.split())
    missing = [str(p) for p in written if str(p) not in ignored]
    assert not missing, f"the snippets write files .gitignore does not cover: {missing}"


def test_every_snippet_has_a_runner():
    languages = {"python", "bash", "rust", "c", "cpp", "text"}
    unknown = [snippet_id(s) + f" ({s[2]})" for s in snippets() if s[2] not in languages]
    assert not unknown, f"code blocks in a language this test cannot run (label them or add a runner): {unknown}"
    assert snippets("python") and snippets("bash") and snippets("rust")


@pytest.mark.parametrize("snippet", snippets("python"), ids=snippet_id)
def test_python_snippet_runs(snippet, workdir):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, "-c", snippet[3]], cwd=workdir, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, f"{snippet_id(snippet)} failed:\n{done.stderr[-3000:]}"


def test_rust_snippets_are_doctests():
    """Each README with a ```rust block is included as a doctest by the root crate (`cargo test` runs it)."""
    lib = (ROOT / "src" / "lib.rs").read_text()
    for readme in sorted({s[0] for s in snippets("rust")}):
        include = f'include_str!("../{readme.as_posix()}")'
        assert include in lib, f"src/lib.rs does not include {readme} as a doctest ({include})"


@pytest.mark.parametrize("snippet", snippets("c") + snippets("cpp"), ids=snippet_id)
def test_c_and_cpp_snippets_use_declared_names(snippet):
    headers = "".join(p.read_text() for p in sorted((ROOT / "crates").glob("*/include/*.h*")))
    names = set(re.findall(r"\b(taskspace_\w+|TASKSPACE_\w+|Taskspace\w+)\b", snippet[3]))
    missing = sorted(n for n in names if not re.search(rf"\b{n}\b", headers))
    assert names and not missing, f"{snippet_id(snippet)} uses names no header declares: {missing}"


def bash_commands() -> list:
    """(snippet id, argv, the block's earlier commands) of every command of every ```bash block (comments
    stripped, `a && b` as two commands)."""
    out = []
    for s in snippets("bash"):
        earlier = []
        for k, line in enumerate(s[3].splitlines()):
            words = shlex.split(line, comments=True)
            while words:
                argv = words[: words.index("&&")] if "&&" in words else words
                words = words[len(argv) + 1 :]
                out.append((f"{snippet_id(s)}+{k}", argv, list(earlier)))
                earlier.append(argv)
    return out


def check_cmake(argv: list, earlier: list) -> None:
    """A cmake command of a README: configure a project of the repository, build or install what an earlier
    command configured."""
    configured = {}
    for a in earlier:
        if a[:1] == ["cmake"] and "-S" in a and "-B" in a:
            configured[a[a.index("-B") + 1]] = a[a.index("-S") + 1]
    if "-S" in argv:
        source = argv[argv.index("-S") + 1]
        assert (ROOT / source / "CMakeLists.txt").is_file(), f"{shlex.join(argv)}: no {source}/CMakeLists.txt"
        assert "-B" in argv, f"{shlex.join(argv)}: configure out of the source tree with -B"
        return
    for flag in ("--build", "--install"):
        if flag in argv:
            build = argv[argv.index(flag) + 1]
            assert build in configured, f"{shlex.join(argv)}: {build} is not configured by an earlier command"
            return
    raise AssertionError(f"no check for the cmake command {shlex.join(argv)}")


def built_program(argv: list, earlier: list) -> bool:
    """Whether `argv` runs a program of a CMake build directory configured earlier (checked to be a target)."""
    for a in earlier:
        if a[:1] == ["cmake"] and "-S" in a and "-B" in a:
            build, source = a[a.index("-B") + 1], a[a.index("-S") + 1]
            if argv[0].startswith(build.rstrip("/") + "/"):
                target = argv[0][len(build.rstrip("/")) + 1 :]
                cmake = (ROOT / source / "CMakeLists.txt").read_text()
                assert re.search(rf"add_executable\(\s*{re.escape(target)}\b", cmake), f"{argv[0]} is not a target of {source}"
                return True
    return False


def command(argv: list, examples_fn) -> tuple:
    """The argv to run for a README command, and whether only its help is checked."""
    help_only = any(tuple(a for a in argv if a != "--release")[: len(h)] == h for h in HELP_ONLY)
    if argv[0] == "python" and argv[1:3] == ["-m", "taskspace"]:
        return [sys.executable, *argv[1:]], help_only
    if argv[0] == "python":
        return [sys.executable, *argv[1:]], help_only
    if argv[:2] == ["cargo", "run"]:
        rest = [a for a in argv[2:] if a != "--release"]
        assert rest[0] == "--example", f"only `cargo run [--release] --example NAME [-- ARGS]` has a runner: {argv}"
        name = rest[1]
        args = rest[3:] if len(rest) > 2 and rest[2] == "--" else rest[2:]
        binaries = examples_fn()
        assert name in binaries, f"no example named {name} (examples: {sorted(binaries)})"
        return [binaries[name], *args], help_only
    raise AssertionError(f"no runner for the README command {shlex.join(argv)}")


@pytest.mark.parametrize("item", bash_commands(), ids=lambda item: item[0])
def test_bash_command(item, workdir, request):
    _id, argv, earlier = item
    if argv[0] == "cmake":
        check_cmake(argv, earlier)
        return
    if built_program(argv, earlier):
        return
    if argv[:2] == ["bash", "scripts/test.sh"]:
        # The suite itself: it parses, and CI runs it.
        assert subprocess.run(["bash", "-n", str(ROOT / "scripts" / "test.sh")]).returncode == 0
        assert "bash scripts/test.sh" in (ROOT / ".ci" / "run").read_text()
        return
    if argv[:2] == ["pip", "install"]:
        # scripts/test.sh runs `pip install .`; an extra must be one the package declares.
        pyproject = (ROOT / "pyproject.toml").read_text()
        section = pyproject.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
        extras = set(re.findall(r"^([A-Za-z0-9_-]+)\s*=", section, re.M))
        for target in argv[2:]:
            m = re.fullmatch(r"\.(?:\[(?P<extras>[a-z,]+)\])?", target)
            assert m, f"pip install of {target!r}: the README installs the checkout (`.` or `.[extra]`)"
            for extra in (m.group("extras") or "").split(",") if m.group("extras") else []:
                assert extra in extras, f"pip install {target}: no extra {extra!r} (extras: {sorted(extras)})"
        return
    if argv[0] == "dask":
        # A Dask service (it runs until stopped): the installed CLI has the subcommand and its options.
        dask = Path(sys.executable).parent / "dask"
        done = subprocess.run([str(dask), argv[1], "--help"], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        for option in [a.split("=")[0] for a in argv[2:] if a.startswith("--")]:
            assert option in done.stdout, f"{shlex.join(argv)}: {option} is not in its --help"
        return
    run, help_only = command(argv, lambda: request.getfixturevalue("examples"))
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if help_only:
        # The program and its subcommand (the words before the first option), then --help.
        first_option = next((k for k, a in enumerate(run) if a.startswith("--")), len(run))
        done = subprocess.run([*run[:first_option], "--help"], cwd=workdir, capture_output=True, text=True, timeout=600, env=env)
        assert done.returncode == 0, done.stderr
        for option in [a.split("=")[0] for a in run[first_option:] if a.startswith("--")]:
            assert option in done.stdout, f"{shlex.join(argv)}: {option} is not in its --help"
        return
    done = subprocess.run(run, cwd=workdir, capture_output=True, text=True, timeout=900, env=env)
    assert done.returncode == 0, f"{shlex.join(argv)} failed:\n{done.stderr[-3000:]}"
    assert done.stdout.strip() or done.stderr.strip(), f"{shlex.join(argv)} printed nothing"
