"""Thread loans: the local pool lends cores no waiting run can use to a running run, and takes
them back when a run can start; the run follows its file at progress ticks."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numba
import pytest

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study  # noqa: E402
from sleeperstudy.study import loans  # noqa: E402
from sleeperstudy.study.executors import run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.progress import NullReporter  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"


class Lines(NullReporter):
    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def line(self, text: str) -> None:
        self.lines.append(text)


class Etas:
    """A store whose runs report the given times left."""

    def __init__(self, eta: dict[str, float]) -> None:
        self.eta = eta

    def progress(self, key: str) -> dict:
        return {"run_eta_s": self.eta.get(key)}


def _threads(book: loans.ThreadLoans, key: str) -> int:
    return json.loads(Path(book.path(key)).read_text())


def test_idle_cores_go_to_the_run_with_most_time_left_and_come_back(monkeypatch):
    monkeypatch.setattr(loans, "LEND_EVERY_S", 0.0)
    book = loans.ThreadLoans(Etas({"a": 4000.0, "b": 9000.0}), Lines())
    try:
        book.started("a", 1)
        book.started("b", 1)
        assert (_threads(book, "a"), _threads(book, "b"), book.in_use()) == (1, 1, 2)
        book.lend(2)
        assert (_threads(book, "a"), _threads(book, "b"), book.in_use()) == (1, 3, 4)
        book.reclaim()
        assert (_threads(book, "b"), book.in_use()) == (1, 2)
        book.ended("a")
        assert book.in_use() == 1
    finally:
        book.close()
    assert not book.folder.exists()


def test_no_loan_to_a_run_about_to_finish(monkeypatch):
    monkeypatch.setattr(loans, "LEND_EVERY_S", 0.0)
    book = loans.ThreadLoans(Etas({"a": loans.LEND_MIN_ETA_S / 2}), Lines())
    try:
        book.started("a", 1)
        book.lend(1)
        assert _threads(book, "a") == 1 and book.in_use() == 1
        book.lend(0)
        assert book.in_use() == 1
    finally:
        book.close()


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs numba's pool of 2 threads")
def test_a_run_takes_the_thread_count_of_its_file_at_a_tick(tmp_path, monkeypatch):
    monkeypatch.setattr(loans, "FOLLOW_EVERY_S", 0.0)
    seen = []

    class Sink:
        def __call__(self, *args):
            seen.append(("call", args))

        def update(self, record):
            seen.append(("update", record))

    path = tmp_path / "threads"
    follow = loans.FollowLoan(Sink(), str(path))
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        follow.update({"event": "tick"})  # no file yet: unchanged
        assert numba.get_num_threads() == 1
        path.write_text("2\n")
        follow(0.5, "stage")
        assert numba.get_num_threads() == 2
        path.write_text("not a number")
        follow.update({"event": "tick"})
        assert numba.get_num_threads() == 2
        path.write_text("1000")  # capped at numba's pool
        follow.update({"event": "tick"})
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    finally:
        numba.set_num_threads(before)
    assert seen == [("update", {"event": "tick"}), ("call", (0.5, "stage"))] + [("update", {"event": "tick"})] * 2


def test_a_study_lends_its_idle_core_and_still_finishes_every_run(tmp_path, monkeypatch):
    # every run says it has long to go, so the pool lends whenever a core would idle: at the
    # latest when the last load runs alone
    monkeypatch.setattr(loans, "LEND_EVERY_S", 0.0)
    monkeypatch.setattr(loans, "_eta", lambda record: 1e9)
    graph = build_graph(load_study(STUDIES / "quick.toml").expand())
    reporter = Lines()
    out = run_local(graph, RunStore(tmp_path / "runs"), study_fakes.RUNNERS, workers=2, threads=1, cores=2,
                    reporter=reporter)  # fmt: skip
    assert out.ok and out.counts() == {"done": 8}
    lent = [line for line in reporter.lines if "lent 1 idle core" in line]
    assert lent, reporter.lines
