"""``empirics.atomic.write_new_text``: a benchmark's record never replaces an earlier one,
even when several writers pick a name at once."""

from __future__ import annotations

import threading

from empirics.atomic import write_new_text


def test_each_write_takes_the_first_free_name_and_keeps_every_earlier_file(tmp_path):
    """Writes of one stem go to run.json, run.1.json, ...; a name taken by another file is
    skipped, and every file keeps what was written to it."""
    (tmp_path / "run.2.json").write_text("someone else's")
    paths = [write_new_text(tmp_path, "run", f"text {i}") for i in range(4)]
    assert [p.name for p in paths] == ["run.json", "run.1.json", "run.3.json", "run.4.json"]
    assert [p.read_text() for p in paths] == [f"text {i}" for i in range(4)]
    assert (tmp_path / "run.2.json").read_text() == "someone else's"


def test_writers_at_once_get_a_file_each(tmp_path):
    """Sixteen threads writing one stem together leave sixteen files, each with its own
    text: a name is claimed by an exclusive create before it is written."""
    barrier = threading.Barrier(16)

    def write(i: int) -> None:
        barrier.wait()
        write_new_text(tmp_path, "run", f"writer {i}")

    threads = [threading.Thread(target=write, args=(i,)) for i in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    texts = sorted(p.read_text() for p in tmp_path.glob("run*.json"))
    assert texts == sorted(f"writer {i}" for i in range(16))
