#!/usr/bin/env python3
"""How many of a stream run's answers were in flight while one thread ran (README, "One source of
those hiccups, found"): `posetree stream --answers-csv` gives each answer's arrival and latency,
`perf sched timehist` of a `perf record -k CLOCK_MONOTONIC -e sched:sched_switch -a` recording
gives every run of every thread, on the same clock.

  answers_in_thread_runs.py ANSWERS_CSV TIMEHIST_TXT THREAD [--slow-ms 2]

THREAD is matched against the start of the task name (kdamond matches kdamond.0[351]).
"""
import argparse
import csv
import statistics
import sys


def read_answers(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "arrived_s" not in rows[0] or "latency_ms" not in rows[0]:
        sys.exit(f"{path}: not a posetree stream --answers-csv file")
    answers = []
    for line, row in enumerate(rows, start=2):
        try:
            answers.append((float(row["arrived_s"]), float(row["latency_ms"])))
        except ValueError:
            sys.exit(f"{path}:{line}: arrived_s and latency_ms must be numbers")
    return answers


def read_runs(path, thread):
    """(start, end) in seconds of every run of `thread`: timehist prints a run's end time and,
    last, its run time in ms."""
    runs = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if len(fields) < 6 or not fields[2].startswith(thread):
                continue
            try:
                end, run_ms = float(fields[0]), float(fields[-1])
            except ValueError:
                continue
            runs.append((end - run_ms / 1e3, end))
    return runs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("answers_csv")
    parser.add_argument("timehist")
    parser.add_argument("thread")
    parser.add_argument("--slow-ms", type=float, default=2.0)
    a = parser.parse_args()
    answers = read_answers(a.answers_csv)
    runs = read_runs(a.timehist, a.thread)
    if not answers:
        sys.exit(f"{a.answers_csv}: no answers")
    first, last = min(t for t, _ in answers), max(t for t, _ in answers)
    runs = [r for r in runs if r[1] > first and r[0] < last]
    busy = sum(min(e, last) - max(s, first) for s, e in runs)

    def in_a_run(arrived, latency_ms):
        sent = arrived - latency_ms / 1e3
        return any(s < arrived and e > sent for s, e in runs)

    inside = [lat for t, lat in answers if in_a_run(t, lat)]
    slow = [(t, lat) for t, lat in answers if lat >= a.slow_ms]
    slow_inside = sum(1 for t, lat in slow if in_a_run(t, lat))
    span = last - first
    print(f"{len(answers)} answers over {span:.1f} s, p50 "
          f"{statistics.median(lat for _, lat in answers):.2f} ms")
    print(f"{a.thread}: {len(runs)} runs, {100 * busy / span:.2f} % of the time"
          f"{f', longest {max(e - s for s, e in runs) * 1e3:.2f} ms' if runs else ''}")
    median_inside = f", median {statistics.median(inside):.2f} ms" if inside else ""
    print(f"answers in flight during its runs: {len(inside)}{median_inside}")
    share = f" ({100 * slow_inside / len(slow):.0f} %)" if slow else ""
    print(f"answers of {a.slow_ms:g} ms or more: {len(slow)}, in flight during its runs: "
          f"{slow_inside}{share}")


if __name__ == "__main__":
    main()
