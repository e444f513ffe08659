"""Only app/'s UI may import textual or rich: the domain packages, the lab session (app/lab/) and the
network (app/network/) stay plain Python."""

import json
import subprocess
import sys


def loaded_after(imports: str, packages: tuple[str, ...]) -> list[str]:
    """The modules of `packages` loaded in a fresh interpreter once `imports` (statements) ran."""
    code = (f"import json, sys\n{imports}\n"
            f"print(json.dumps(sorted(k for k in sys.modules if k.split('.')[0] in {packages!r})))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_domain_packages_do_not_import_textual_or_rich():
    code = (
        "import json, sys, pkgutil, importlib\n"
        "import rhino, vision, recordings, app.lab, app.network\n"
        "for pkg in (rhino, vision, recordings, app.lab, app.network):\n"
        "    for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
        "        if m.name in ('rhino.model.symbolic',):\n"
        "            continue\n"
        "        importlib.import_module(m.name)\n"
        "print(json.dumps(sorted(k for k in sys.modules if k.split('.')[0] in ('textual', 'rich'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


def test_sympy_is_not_loaded_by_the_kinematics():
    code = "import sys, rhino.model.arm, rhino.model.kinematics, rhino.model.robotica; print('sympy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_start_loads_no_feature_used_later():
    """Issue 27: the first screen's imports (`app.main`, the `rhino-lab` command's module) leave the
    Foxglove SDK, Zenoh, sympy and the help screen's Markdown to the features that use them."""
    assert loaded_after("import app.main, app.cli", ("foxglove", "zenoh", "sympy", "markdown_it")) == []


def test_the_recordings_codec_loads_no_vision_pipeline():
    """`import vision.scene` (the codec's) loads the scene, not the package's pipeline and OpenCV."""
    code = "import sys, vision.scene; print(json.dumps(['vision.pipeline' in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", "import json; " + code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [False]
