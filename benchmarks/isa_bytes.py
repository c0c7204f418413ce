"""Which CPU-dependent kernels change the learned bytes: the same short approach run in process
(``benchmarks/determinism.py``'s budgets) under environments that make this machine take the code
paths an older CPU would, each compared file by file with the run as this machine is.

A difference means two machines whose CPUs differ in that feature can learn different bytes from
the same seed and code. Prints one JSON object last::

    .venv/bin/python benchmarks/isa_bytes.py --robot hoap1 --seed 3
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from orchestrator.golden import changed_files, learn

#: Each variant's environment: the feature sets a CPU without them would leave out.
VARIANTS: dict[str, dict[str, str]] = {
    "as this machine is": {},
    "torch AVX2 kernels (ATEN_CPU_CAPABILITY=avx2)": {"ATEN_CPU_CAPABILITY": "avx2"},
    "torch without SIMD (ATEN_CPU_CAPABILITY=default)": {"ATEN_CPU_CAPABILITY": "default"},
    "OpenBLAS as on Haswell (OPENBLAS_CORETYPE)": {"OPENBLAS_CORETYPE": "Haswell"},
    "OpenCV without AVX, AVX2 and AVX-512 (OPENCV_CPU_DISABLE)": {
        "OPENCV_CPU_DISABLE": "AVX512_SKX,AVX512_COMMON,AVX512_ICL,AVX512_CLX,AVX512_CNL,"
        "AVX2,FMA3,AVX"
    },
    "OpenCV without AVX-512 only": {
        "OPENCV_CPU_DISABLE": "AVX512_SKX,AVX512_COMMON,AVX512_ICL,AVX512_CLX,AVX512_CNL"
    },
}


def one(robot: str, seed: int) -> None:
    """The run itself, in a child process (its libraries read the environment when they load)."""
    scenario = f"approach-{robot}"
    print(json.dumps(learn([scenario], seed)[scenario]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="hoap1")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        one(args.robot, args.seed)
        return
    root = Path(__file__).resolve().parents[1]
    stored: dict[str, dict[str, str]] = {}
    for name, env in VARIANTS.items():
        done = subprocess.run(
            [
                sys.executable,
                __file__,
                "--one",
                "--robot",
                args.robot,
                "--seed",
                str(args.seed),
            ],
            cwd=root,
            env=os.environ | env,
            capture_output=True,
            text=True,
            check=True,
        )
        stored[name] = json.loads(done.stdout.strip().splitlines()[-1])
    reference = stored["as this machine is"]
    print(
        json.dumps(
            {
                "robot": args.robot,
                "seed": args.seed,
                "differs": {
                    name: changed_files(reference, files) for name, files in stored.items()
                },
            }
        )
    )


if __name__ == "__main__":
    main()
