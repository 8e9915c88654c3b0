"""How separable are the simulated point and grasp movements by one diagnostic feature?

Trains a 1-nearest-neighbour classifier on the index-tip position at the end
of the reach (the frame farthest from the start) on the training set of
``paper_protocol`` and labels its test set, for several seeds; prints the
classification rate overall and per row of the test raster (near to far),
and how long the whole protocol takes to simulate. The paper's point is that
such diagnostic features fail while the PHMM succeeds (about 94 %). Run by
hand:

    .venv/bin/python benchmarks/diagnostic_baseline.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from parametric_hmm.datasets import diagnostic_baseline, paper_protocol


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default: 5)")
    args = parser.parse_args(argv)
    rates, wall, cpu = [], [], []
    for seed in range(args.seeds):
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        protocol = paper_protocol(seed)
        wall.append(time.perf_counter() - start_wall)
        cpu.append(time.process_time() - start_cpu)
        result = diagnostic_baseline(protocol["train"], protocol["test"])
        rates.append(result.accuracy)
        rows = protocol["test"].settings[:, 1]
        correct = np.array(result.predicted) == np.array(result.labels)
        per_row = "  ".join(
            f"y={100 * y:.1f} cm: {100 * correct[rows == y].mean():5.1f} %" for y in np.unique(rows)
        )
        print(f"seed {seed}: 1-NN on the index tip {100 * result.accuracy:5.1f} %   ({per_row})")
    print(
        f"mean over {args.seeds} seeds: {100 * np.mean(rates):.1f} % "
        f"(min {100 * min(rates):.1f} %, max {100 * max(rates):.1f} %)"
    )
    print(
        f"simulating the paper protocol (2 x (90 + 140) movements): median "
        f"{np.median(wall):.2f} s wall, {np.median(cpu):.2f} s CPU"
    )


if __name__ == "__main__":
    main()
