"""Vision speed, side by side in one run, at 640x480 and 1920x1080, on one thread.

Each contender starts from the same BGR frame and ends with the objects and
their centroids. The frames: the synthetic camera's default scene (six blocks
on a pegboard, about 240 holes, noise) at 640x480 and 1920x1080, and a dense
pegboard at 640x480 (about 700 holes beside six blocks, under a lighting
gradient), which is what a real photograph of the lab table looks like to the
labeling: hundreds of small components, nearly all of them noise.

- bare OpenCV: cvtColor, threshold with THRESH_OTSU, connectedComponentsWithStats
  (connectivity 4) and the area filter; nothing else.
- our pipeline, OpenCV engine: the same plus our histogram and Otsu, the
  thresholded view, automatic noise threshold, object table, stable colours
  and the coloured objects view with crosshairs. Goal <= 1.25x bare OpenCV.
- our pipeline, numpy engine (the lab's two-pass algorithm): goal <= 2x.
- scikit-image (bench extra): threshold_otsu + label + regionprops (area,
  centroid, bbox of every region), and its fastest route, label + bincount
  statistics. Both are given OpenCV's grey image, so they skip the colour step.

`make test` runs each once (--benchmark-disable); `make bench` measures, prints
the ratios and checks the goals.
"""

import timeit

import cv2
import numpy as np
import pytest

from vision.pipeline import VisionParams, analyze
from vision.scene import default_scene
from vision.synthetic import render_scene

cv2.setNumThreads(1)

SIZES = {"640x480": (480, 640), "1920x1080": (1080, 1920), "pegboard 640x480": (480, 640)}
_FRAMES: dict[str, np.ndarray] = {}
BLOCKS_RC_BGR = [((60, 80), (40, 40, 200)), ((200, 300), (30, 110, 40)), ((320, 120), (190, 90, 40)),
                 ((100, 450), (30, 30, 30)), ((350, 500), (20, 80, 160)), ((250, 40), (140, 40, 140))]


def pegboard_frame(rows: int = 480, cols: int = 640, pitch_px: int = 20, seed: int = 0) -> np.ndarray:
    """A light board drilled every `pitch_px` (holes of 5x5 px), six 44 px blocks, a gradient, noise."""
    rng = np.random.default_rng(seed)
    image = np.full((rows, cols, 3), (170, 175, 180), np.float32)
    image += np.linspace(-15, 15, cols, dtype=np.float32)[None, :, None]
    for r in range(8, rows - 8, pitch_px):
        for c in range(8, cols - 8, pitch_px):
            image[r : r + 5, c : c + 5] = (60, 55, 50)
    for (r, c), bgr in BLOCKS_RC_BGR:
        image[r : r + 44, c : c + 44] = bgr
    image += rng.normal(0, 4, image.shape).astype(np.float32)
    return np.clip(image, 0, 255).astype(np.uint8)


def _frame(size: str) -> np.ndarray:
    if size not in _FRAMES:
        if size.startswith("pegboard"):
            _FRAMES[size] = pegboard_frame(*SIZES[size])
        else:
            _FRAMES[size] = render_scene(default_scene(*SIZES[size]), np.random.default_rng(0))
    return _FRAMES[size]


def _min_area(frame: np.ndarray) -> int:
    return analyze(frame).min_area_px


def bare_opencv(frame: np.ndarray, min_area_px: int):
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    _, objects = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY_INV | cv2.THRESH_OTSU)
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(
        objects, connectivity=4, ltype=cv2.CV_32S
    )
    keep = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= min_area_px) + 1
    return labels, stats[keep], centroids[keep]


def ours(frame: np.ndarray, engine: str):
    return analyze(frame, VisionParams(engine=engine))


def skimage_regionprops(gray: np.ndarray, min_area_px: int):
    from skimage.filters import threshold_otsu
    from skimage.measure import label, regionprops

    t = threshold_otsu(gray)
    labels = label(gray <= t, connectivity=1)
    return [(r.area, r.centroid, r.bbox) for r in regionprops(labels) if r.area >= min_area_px]


def skimage_bincount(gray: np.ndarray, min_area_px: int):
    from skimage.filters import threshold_otsu
    from skimage.measure import label

    t = threshold_otsu(gray)
    labels = label(gray <= t, connectivity=1).ravel()
    area = np.bincount(labels)
    rows, cols = np.divmod(np.arange(labels.size), gray.shape[1])
    sum_r = np.bincount(labels, weights=rows)
    sum_c = np.bincount(labels, weights=cols)
    keep = np.flatnonzero(area[1:] >= min_area_px) + 1
    return area[keep], sum_r[keep] / area[keep], sum_c[keep] / area[keep]


def _interleaved_best_s(contenders: dict, number: int, rounds: int = 15) -> dict[str, float]:
    """Per-call time of each contender, best of `rounds`, taken in turn round by round.

    Taking turns spreads any load from the rest of the machine over all
    contenders alike, and the best round is the least disturbed one.
    """
    best = dict.fromkeys(contenders, float("inf"))
    for _ in range(rounds):
        for name, fn in contenders.items():
            best[name] = min(best[name], timeit.timeit(fn, number=number) / number)
    return best


def test_the_pegboard_frame_is_hundreds_of_holes_and_six_blocks():
    result = analyze(_frame("pegboard 640x480"))
    assert result.components.count > 700
    assert result.object_count == len(BLOCKS_RC_BGR)


@pytest.mark.parametrize("size", SIZES)
def test_bare_opencv(benchmark, size):
    frame = _frame(size)
    labels, stats, _ = benchmark(bare_opencv, frame, _min_area(frame))
    assert labels.shape == frame.shape[:2] and len(stats) >= 4


@pytest.mark.parametrize("engine", ["opencv", "numpy"])
@pytest.mark.parametrize("size", SIZES)
def test_our_pipeline(benchmark, size, engine):
    frame = _frame(size)
    result = benchmark(ours, frame, engine)
    _, stats, _ = bare_opencv(frame, result.min_area_px)
    assert result.object_count == len(stats)


@pytest.mark.parametrize("size", SIZES)
def test_skimage_regionprops(benchmark, size):
    pytest.importorskip("skimage", reason="bench extra not installed (make bench)")
    frame = _frame(size)
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    regions = benchmark(skimage_regionprops, gray, _min_area(frame))
    assert len(regions) == analyze(frame).object_count


@pytest.mark.parametrize("size", SIZES)
def test_ratios(benchmark, size, capsys):
    """All contenders timed in turn on the same frame; prints the ratios and checks the goals."""
    frame = _frame(size)
    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    min_area = _min_area(frame)
    benchmark(bare_opencv, frame, min_area)
    if benchmark.disabled:
        return
    number = 2 if size == "1920x1080" else 10
    contenders = {
        "bare": lambda: bare_opencv(frame, min_area),
        "ours_cv": lambda: ours(frame, "opencv"),
        "ours_np": lambda: ours(frame, "numpy"),
    }
    try:
        import skimage  # noqa: F401
    except ImportError:
        have_skimage = False
    else:
        have_skimage = True
        contenders["sk_props"] = lambda: skimage_regionprops(gray, min_area)
        contenders["sk_fast"] = lambda: skimage_bincount(gray, min_area)
    t = _interleaved_best_s(contenders, number)
    bare, ours_cv, ours_np = t["bare"], t["ours_cv"], t["ours_np"]
    line = (
        f"{size}: bare OpenCV {bare * 1e3:.2f} ms | ours+opencv {ours_cv * 1e3:.2f} ms "
        f"({ours_cv / bare:.2f}x) | ours+numpy {ours_np * 1e3:.2f} ms ({ours_np / bare:.2f}x)"
    )
    if have_skimage:
        line += (
            f" | skimage regionprops {t['sk_props'] * 1e3:.2f} ms ({t['sk_props'] / bare:.2f}x)"
            f" | skimage label+bincount {t['sk_fast'] * 1e3:.2f} ms ({t['sk_fast'] / bare:.2f}x)"
        )
    else:
        line += " | scikit-image not installed"
    with capsys.disabled():
        print(f"\n[bench] {line}")
    assert ours_cv / bare <= 1.25, line
    assert ours_np / bare <= 2.0, line


def test_labeling_worst_case_dense_noise(benchmark, capsys):
    """No goal: the engines alone on a 1920x1080 mask of random noise (half the pixels set).

    Hundreds of thousands of runs and equivalences: the numpy engine's worst
    case, printed so the figures above are not read as the whole story.
    """
    from vision.labeling import label_numpy, label_opencv, same_partition

    mask = np.random.default_rng(0).random((1080, 1920)) < 0.5
    ours_np = benchmark(label_numpy, mask)
    if benchmark.disabled:
        return
    cv = label_opencv(mask)
    assert same_partition(ours_np.labels, cv.labels)
    t = _interleaved_best_s({"np": lambda: label_numpy(mask), "cv": lambda: label_opencv(mask)},
                            number=1, rounds=5)
    with capsys.disabled():
        print(f"\n[bench] dense noise 1920x1080, labeling only: numpy {t['np'] * 1e3:.1f} ms | "
              f"OpenCV {t['cv'] * 1e3:.1f} ms ({t['np'] / t['cv']:.1f}x)")
