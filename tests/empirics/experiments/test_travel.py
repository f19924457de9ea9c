"""What travels to the device machine: the claims of ``empirics.experiments.travel``."""

import subprocess

from empirics.experiments.travel import (
    BLOCK,
    SNAPSHOT_DIR,
    TREE_LIMIT_BYTES,
    footprint,
    path_bytes,
    snapshot_bytes,
    travel,
    travelling_files,
)


def _git(root, *args):
    subprocess.run(["git", *args], cwd=root, check=True, capture_output=True)


def _checkout(tmp_path):
    """A checkout with a tracked file, an untracked one, an ignored one and a deleted one."""
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "config", "user.email", "t@t")
    _git(tmp_path, "config", "user.name", "t")
    (tmp_path / ".gitignore").write_text("/.whl/\n/.gpu_tree/\nignored.bin\n")
    (tmp_path / "empirics").mkdir()
    (tmp_path / "empirics" / "code.py").write_bytes(bytes(1000))
    (tmp_path / "gone.bin").write_bytes(bytes(500))
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-q", "-m", "x")
    (tmp_path / "gone.bin").unlink()
    (tmp_path / "new.bin").write_bytes(bytes(300))
    (tmp_path / "ignored.bin").write_bytes(bytes(7000))
    return tmp_path


def test_the_tree_is_tracked_files_that_exist_and_untracked_ones_not_ignored(tmp_path):
    """Tracked files travel, a deleted tracked file does not, an untracked file does, an
    ignored one does not; each is charged its archive footprint, and the folder that holds
    code.py one header."""
    root = _checkout(tmp_path)
    names = sorted(p.name for p in travelling_files(root))
    assert names == [".gitignore", "code.py", "new.bin"]
    gitignore = footprint((root / ".gitignore").stat().st_size)
    assert travel(root, carry=()).tree == gitignore + footprint(1000) + footprint(300) + BLOCK


def test_carried_paths_count_as_they_are_and_a_missing_snapshot_at_its_code(tmp_path):
    """A carried folder counts its header and its files; the snapshot, not made yet, counts
    the tracked code it would hold, as it would travel; once made, its own files and folders,
    and a link in it a header alone (what it points to stays behind), so that the snapshot
    made weighs what it was priced at plus the link."""
    root = _checkout(tmp_path)
    (root / ".whl").mkdir()
    (root / ".whl" / "w.whl").write_bytes(bytes(2000))
    t = travel(root)
    whl = BLOCK + footprint(2000)
    priced = BLOCK + BLOCK + footprint(1000)  # .gpu_tree/, empirics/, code.py
    assert t.carried == {".whl": whl, SNAPSHOT_DIR: priced}
    assert priced == snapshot_bytes(root)
    snap = root / SNAPSHOT_DIR
    (snap / "empirics").mkdir(parents=True)
    (snap / "empirics" / "code.py").write_bytes(bytes(1000))
    (snap / "results").symlink_to("../empirics")
    assert travel(root).carried[SNAPSHOT_DIR] == priced + BLOCK
    assert travel(root).room == TREE_LIMIT_BYTES - travel(root).total


def test_a_path_that_does_not_exist_weighs_nothing(tmp_path):
    assert path_bytes(tmp_path / "none") == 0


def test_the_modules_examples_hold():
    """The docstring examples of ``travel`` (``Travel.describe``'s line) are checked."""
    import doctest

    from empirics.experiments import travel as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0


def _paused(tmp_path, name, meta):
    """A ``ck_<name>.tgz`` as the queue returns it: the run folder with its ``state.npz``."""
    import tarfile

    import numpy as np

    from empirics.ppo import checkpoint

    run = tmp_path / "ck" / name
    run.mkdir(parents=True)
    checkpoint.save(run / "state.npz", {"w": np.zeros(3, np.float32)}, meta)
    out = tmp_path / "resume" / f"ck_{name}.tgz"
    out.parent.mkdir(exist_ok=True)
    with tarfile.open(out, "w:gz") as tar:
        tar.add(run, arcname=name)
    return out


def test_a_paused_checkpoint_is_finished_once_the_ledger_holds_every_seed(tmp_path):
    """A paused run's file names the ledger keys of its seeds (each packed job by its own
    spec and label); it is finished when every key is recorded, not before; a file with no
    readable state is never called finished."""
    from empirics.experiments.travel import finished_resume_files, resume_keys

    config = {"arena": "toy", "total_steps": 96}
    one = _paused(tmp_path, "a", {"config": config, "spec": "s", "label": "vq_k4", "seeds": [0, 1]})
    pack = [
        {"spec": "p", "label": "vq_k4", "seeds": [0]},
        {"spec": "q", "label": "vq_k4", "seeds": [0]},
    ]
    two = _paused(
        tmp_path,
        "b",
        {"config": config, "spec": "p", "label": "vq_k4", "seeds": [0, 0], "pack": pack},
    )
    (tmp_path / "resume" / "ck_junk.tgz").write_bytes(b"not a tar")
    assert resume_keys(one) == [("s", "toy", "vq_k4", 0, 96), ("s", "toy", "vq_k4", 1, 96)]
    assert resume_keys(two) == [("p", "toy", "vq_k4", 0, 96), ("q", "toy", "vq_k4", 0, 96)]
    held = {("s", "toy", "vq_k4", 0, 96), ("p", "toy", "vq_k4", 0, 96)}
    assert finished_resume_files(tmp_path / "resume", held.__contains__) == []
    held |= {("s", "toy", "vq_k4", 1, 96)}
    assert finished_resume_files(tmp_path / "resume", held.__contains__) == [one]
    held |= {("q", "toy", "vq_k4", 0, 96)}
    assert finished_resume_files(tmp_path / "resume", held.__contains__) == [one, two]


def test_the_snapshot_holds_the_commits_code_and_links_results(tmp_path):
    """The snapshot is the code of the commit, not the working tree's edits; it replaces an
    older snapshot, links ``results`` to the checkout's, and is what ``travel`` then counts."""
    from empirics.experiments.travel import make_snapshot

    root = _checkout(tmp_path)
    (root / "results").mkdir()
    (root / "results" / "ledger.jsonl").write_text("{}\n")
    _git(root, "add", "results")
    _git(root, "commit", "-q", "-m", "results")
    (root / "empirics" / "code.py").write_bytes(bytes(10))  # an edit not committed
    (root / SNAPSHOT_DIR / "stale").mkdir(parents=True)
    snap = make_snapshot(root)
    assert sorted(p.name for p in snap.iterdir()) == ["empirics", "results"]
    assert (snap / "empirics" / "code.py").stat().st_size == 1000
    assert (snap / "results").is_symlink() and (snap / "results" / "ledger.jsonl").is_file()
    # .gpu_tree/, empirics/, code.py, the results link
    assert travel(root).carried[SNAPSHOT_DIR] == BLOCK + BLOCK + footprint(1000) + BLOCK


def test_a_snapshot_of_no_commit_is_refused_in_one_line(capsys):
    """`sweep snapshot --rev` of a name that is no commit: one line on stderr, exit 2, and
    the checkout's snapshot folder is not touched."""
    from empirics.cli import main

    assert main(["sweep", "snapshot", "--rev", "no-such-commit-xyz"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ratebound sweep snapshot: error: git ls-tree")
