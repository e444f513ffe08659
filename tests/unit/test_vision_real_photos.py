"""The blocks preset on real photographs: each object found once, nothing else reported.

The photographs and their hand counts are in tests/data/photos (where they come
from, under which licence and how they were counted: tests/data/SOURCES.md).
Each has what a real table has and the synthetic camera did not: shadows,
glare, objects touching, a pencil like a cable, a dark vignette, the edge of
a lightbox. The lab's default mode ("any") is fooled by every one of them;
`VisionParams(objects="blocks", color_mode=True)` must not be.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from vision.pipeline import VisionParams, VisionResult, analyze
from vision.sources import load_image

DATA = Path(__file__).resolve().parents[1] / "data" / "photos"
EXPECTED = json.loads((DATA / "expected.json").read_text())
TOLERANCE_PX = float(EXPECTED["tolerance_px"])
PHOTOS = sorted(EXPECTED["photos"])


def _roi(photo: str) -> tuple[int, int, int, int] | None:
    roi = EXPECTED["photos"][photo]["roi_rc"]
    return None if roi is None else (roi[0], roi[1], roi[2], roi[3])


def _analyze(photo: str, **params: object) -> VisionResult:
    return analyze(load_image(DATA / photo), VisionParams(roi_rc=_roi(photo), **params))  # type: ignore[arg-type]


def _near(a: list[float] | tuple[float, float], b: list[float] | tuple[float, float]) -> bool:
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= TOLERANCE_PX


def _mismatches(photo: str, result: VisionResult) -> list[str]:
    """What is wrong with the reported objects against the hand count ([] when right).

    Each hand-counted object must lie within TOLERANCE_PX of exactly one
    reported object; a 'may_report' one (grazing the frame) may be matched or
    not; any reported object that matches none of them is one too many.
    """
    expected = EXPECTED["photos"][photo]
    reported = [obj.centroid_rc for obj in result.objects]
    problems = []
    for want in expected["objects"]:
        hits = [c for c in reported if _near(c, want["centroid_rc"])]
        if len(hits) != 1:
            problems.append(f"{want['what']} at {want['centroid_rc']}: {len(hits)} objects within "
                            f"{TOLERANCE_PX:g} px, expected exactly 1")
    allowed = [w["centroid_rc"] for w in expected["objects"] + expected["may_report"]]
    for c in reported:
        if not any(_near(c, w) for w in allowed):
            problems.append(f"reported ({c[0]:.1f}, {c[1]:.1f}), which is none of the hand-counted objects")
    return problems


@pytest.mark.parametrize("photo", PHOTOS)
def test_blocks_preset_reports_each_object_and_nothing_else(photo: str) -> None:
    result = _analyze(photo, objects="blocks", color_mode=True)
    expected = EXPECTED["photos"][photo]
    problems = _mismatches(photo, result)
    assert not problems, f"{photo} ({result.params.mode_text}):\n  " + "\n  ".join(problems)
    # Nothing reported twice: a split block would be matched twice by a may_report entry too.
    optional = sum(any(_near(obj.centroid_rc, w["centroid_rc"]) for obj in result.objects)
                   for w in expected["may_report"])
    assert result.object_count == expected["count"] + optional


@pytest.mark.parametrize("photo", PHOTOS)
def test_the_labs_default_mode_is_fooled_by_each_photo(photo: str) -> None:
    # Each photograph needs the preset: plain Otsu + every component above the
    # noise threshold reports a shadow, a pencil, a vignette, a merged pair ...
    assert _mismatches(photo, _analyze(photo)), f"{photo} would test no filter"


def test_the_hand_counts_are_consistent() -> None:
    assert PHOTOS == sorted(p.name for p in DATA.iterdir() if p.suffix in {".png", ".jpg"})
    for photo, expected in EXPECTED["photos"].items():
        assert expected["count"] == len(expected["objects"]), photo
        image = load_image(DATA / photo)
        rows, cols = image.shape[:2]
        everything = expected["objects"] + expected["may_report"]
        for want in everything:
            r, c = want["centroid_rc"]
            assert 0 <= r < rows and 0 <= c < cols, (photo, want)
        # Two hand-counted objects closer than twice the tolerance could both match one object.
        for i, a in enumerate(everything):
            for b in everything[i + 1:]:
                assert math.dist(a["centroid_rc"], b["centroid_rc"]) > 2 * TOLERANCE_PX, (photo, a, b)
