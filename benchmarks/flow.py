"""Block-matching flow speed and accuracy against OpenCV, on one core (issue 7).

Same synthetic frames for all three: random textures moved by up to ±7 px with a small rotation
and noise, 160×120. ``ours`` is services.vision.flow.block_matching_flow (sub-pixel, as the
service runs it); ``cv2_per_window`` calls cv2.matchTemplate (TM_SQDIFF) per window over the
same 16×16 candidate positions; ``dis`` is dense cv2.DISOpticalFlow (ultrafast) sampled at the
window centres. Prints one JSON object last.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable

import cv2
import numpy as np

from services.vision.flow import block_matching_flow, grid_centers

WIDTH, HEIGHT, WINDOW, SEARCH = 160, 120, 8, 16
GRIDS = {"24": (6, 4), "49": (7, 7)}
MEP_WINDOWS_PER_S = 140 * 30


def _pairs(rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    pairs = []
    for _ in range(count):
        noise = cv2.GaussianBlur(rng.normal(0, 1, (HEIGHT, WIDTH)).astype(np.float32), (0, 0), 1.2)
        prev = np.clip(noise * 60 / noise.std() + 128, 0, 255).astype(np.uint8)
        affine = cv2.getRotationMatrix2D((WIDTH / 2, HEIGHT / 2), rng.uniform(-2, 2), 1.0)
        affine[:, 2] = affine[:, 2] + rng.uniform(-7, 7, 2)
        curr = cv2.warpAffine(prev, affine, (WIDTH, HEIGHT))
        curr = np.clip(curr + rng.normal(0, 3, curr.shape), 0, 255).astype(np.uint8)
        pairs.append((prev, curr, affine))
    return pairs


def _per_window(prev: np.ndarray, curr: np.ndarray, centers: np.ndarray) -> np.ndarray:
    flow = np.empty((len(centers), 2))
    half, reach = WINDOW // 2, SEARCH // 2
    for n, (x, y) in enumerate(centers.astype(int)):
        template = prev[y - half : y + half, x - half : x + half]
        region = curr[
            y - half - reach : y + half + reach - 1, x - half - reach : x + half + reach - 1
        ]
        _, _, best, _ = cv2.minMaxLoc(cv2.matchTemplate(region, template, cv2.TM_SQDIFF))
        flow[n] = (best[0] - reach, best[1] - reach)
    return flow


def _dis() -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST)  # type: ignore[attr-defined]

    def run(prev: np.ndarray, curr: np.ndarray, centers: np.ndarray) -> np.ndarray:
        dense = dis.calc(prev, curr, None)
        xy = centers.astype(int)
        return dense[xy[:, 1], xy[:, 0]].astype(np.float64)

    return run


def _measure(method, pairs, centers, repeats: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    errors = []
    for prev, curr, affine in pairs:
        truth = centers @ affine[:, :2].T + affine[:, 2] - centers
        errors.append(np.linalg.norm(method(prev, curr, centers) - truth, axis=1))
    best_s = np.inf
    for _ in range(repeats):  # best of several passes: the machine is shared
        start = time.perf_counter()
        for prev, curr, _ in pairs:
            method(prev, curr, centers)
        best_s = min(best_s, (time.perf_counter() - start) / len(pairs))
    return 1.0 / best_s, float(np.nanmedian(np.concatenate(errors)))


def main() -> None:
    cv2.setNumThreads(1)
    pairs = _pairs(np.random.default_rng(0), 200)
    methods = {
        "ours": lambda p, c, xy: block_matching_flow(p, c, xy, WINDOW, SEARCH, subpixel=True),
        "cv2_per_window": _per_window,
        "dis": _dis(),
    }
    result: dict[str, dict] = {}
    for name, method in methods.items():
        fps, wps, err = {}, {}, {}
        for label, (columns, rows) in GRIDS.items():
            centers = grid_centers(WIDTH, HEIGHT, columns, rows, WINDOW // 2 + SEARCH // 2)
            fps[label], err[label] = _measure(method, pairs, centers, repeats=5)
            wps[label] = fps[label] * len(centers)
        result[name] = {
            "frames_per_s": {k: round(v, 1) for k, v in fps.items()},
            "windows_per_s": {k: round(v) for k, v in wps.items()},
            "median_err_px": round(float(np.median(list(err.values()))), 3),
            "median_err_px_by_grid": {k: round(v, 3) for k, v in err.items()},
        }
    ours, ref = result["ours"]["frames_per_s"], result["cv2_per_window"]["frames_per_s"]
    result["ours_over_cv2"] = {k: round(ours[k] / ref[k], 2) for k in GRIDS}
    best_wps = max(result["ours"]["windows_per_s"].values())
    result["windows_per_s_over_mep"] = round(best_wps / MEP_WINDOWS_PER_S, 1)
    result["setup"] = {
        "size": f"{WIDTH}x{HEIGHT}",
        "window": WINDOW,
        "search": SEARCH,
        "pairs": len(pairs),
        "threads": cv2.getNumThreads(),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
