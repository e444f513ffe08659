"""Robotica DH files (appendix A) and the symbolic FK."""

import pytest

from rhino.config import load_default_config
from rhino.errors import RoboticaError
from rhino.model.robotica import from_dh_table, parse_robotica, to_dh_table, write_robotica

APPENDIX_A5 = """DOF=3
The Denavit-Hartenberg table:
joint1 = revolute
a1 = a1
alpha1 = 0
d1 = 0
theta1 = q1
joint2 = revolute
a2 = a2
alpha2 = 0
d2 = 0
theta2 = q2
joint3 = revolute
a3 = a3
alpha3 = 0
d3 = 0
theta3 = q3
"""

APPENDIX_A2 = """DOF=2
    (Robotica requires a line between DOF and joint1)
joint1 = revolute
a1 = 3.5
alpha1 = Pi/2
d1 = 4
theta1 = q1
joint2 = prismatic
a2 = 0
alpha2 = 90 Degree
d2 = q2
theta2 = Pi
"""


def test_appendix_a5_example_parses_into_its_table():
    f = parse_robotica(APPENDIX_A5, "example.txt")
    assert f.dof == 3
    for i, j in enumerate(f.joints, start=1):
        assert j.joint_type == "revolute"
        assert (j.a.symbol, j.a.constant) == (f"a{i}", 0.0)
        assert (j.alpha.symbol, j.alpha.constant) == (None, 0.0)
        assert (j.d.symbol, j.d.constant) == (None, 0.0)
        assert (j.theta.symbol, j.theta.constant) == (f"q{i}", 0.0)


def test_appendix_a2_value_forms():
    f = parse_robotica(APPENDIX_A2)
    t = to_dh_table(f)
    assert t.rows[0].alpha_deg == pytest.approx(90.0)
    assert t.rows[1].alpha_deg == pytest.approx(90.0)
    assert t.rows[1].joint_type == "prismatic"
    assert t.rows[1].theta_offset_deg == pytest.approx(180.0)
    assert (t.rows[0].a_cm, t.rows[0].d_cm) == (3.5, 4.0)


@pytest.mark.parametrize(
    ("text", "deg"),
    [("Pi/2", 90.0), ("-Pi/2", -90.0), ("90 Degree", 90.0), ("2 Pi/3", 120.0), ("Pi", 180.0),
     ("1.5707963267948966", 90.0), ("0", 0.0), ("-45 Degree", -45.0), ("Pi/4 + 45 Degree", 90.0)],
)
def test_angle_values(text, deg):
    f = parse_robotica(f"DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = {text}\nd1 = 0\ntheta1 = q1\n")
    assert f.joints[0].alpha.constant == pytest.approx(deg)


def test_symbol_plus_offset():
    f = parse_robotica("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = 0\nd1 = 0\ntheta1 = q1 + Pi/2\n")
    assert (f.joints[0].theta.symbol, f.joints[0].theta.constant) == ("q1", pytest.approx(90.0))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("joint1 = revolute", "line 1: 'joint1 = revolute': expected the first line to be DOF=n"),
        ("DOF=two", "line 1: 'DOF=two': expected DOF to be a whole number"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = Pi/\nd1 = 0\ntheta1 = q1", "line 5: alpha1 = 'Pi/': an incomplete term"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 2 Degree\nalpha1 = 0\nd1 = 0\ntheta1 = q1", "line 4: a1 = '2 Degree': Degree marks an angle, not a length"),
        ("DOF=1\nx\njoint1 = hinge\na1 = 1\nalpha1 = 0\nd1 = 0\ntheta1 = q1", "joint1 = 'hinge': expected revolute or prismatic"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = 0\nd1 = 0", "joint 1: missing theta1"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 1\na1 = 2\nalpha1 = 0\nd1 = 0\ntheta1 = q1", "line 5: 'a1 = 2': a1 is given twice (first on line 4)"),
        ("DOF=1\nx\njoint1 = revolute\na2 = 1", "line 4: 'a2 = 1': joint 2 is outside 1..1"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = 0\nd1 = 0\ntheta1 = q1\nwhat is this", "line 8: 'what is this': expected `name = value`"),
        ("DOF=1\nx\njoint1 = revolute\na1 = 1\nalpha1 = 0 $\nd1 = 0\ntheta1 = q1", "line 5: alpha1 = '0 $': unexpected '$'"),
        ("", "empty file"),
    ],
)
def test_malformed_lines_name_the_line_and_what_was_expected(text, message):
    with pytest.raises(RoboticaError) as info:
        parse_robotica(text, "bad.txt")
    assert message in str(info.value)
    assert str(info.value).startswith("bad.txt")


def test_symbolic_lengths_cannot_be_computed_with():
    with pytest.raises(RoboticaError, match="line 4: a1 = a1: the symbol a1 is never given a value .*give a1 as a number"):
        to_dh_table(parse_robotica(APPENDIX_A5, "example.txt"))


def test_write_then_read_gives_the_same_table():
    table = load_default_config().dh
    text = write_robotica(from_dh_table(table))
    again = to_dh_table(parse_robotica(text))
    for a, b in zip(table.rows, again.rows, strict=True):
        assert (a.a_cm, a.d_cm, a.joint_type) == (b.a_cm, b.d_cm, b.joint_type)
        assert a.alpha_deg == pytest.approx(b.alpha_deg)
        assert a.theta_offset_deg == pytest.approx(b.theta_offset_deg)


def test_symbolic_fk_in_compact_notation():
    from rhino.model.symbolic import symbolic_fk

    sym = symbolic_fk(load_default_config().dh)
    x, y, z = sym.position_text()
    assert x == "c1 (a2 c2 + a3 c23 + a4 c234 + d5 s234)"
    assert y == "s1 (a2 c2 + a3 c23 + a4 c234 + d5 s234)"
    assert z == "a2 s2 + a3 s23 + a4 s234 - c234 d5 + d1"
    assert "c_{234}" in sym.position_latex()[0]
    assert sym.values == {"d1": 26.04, "a2": 22.86, "a3": 22.86, "a4": 0.95, "d5": 16.83}
    assert sym.transform_text()[2][2] == "-c234"


def test_symbolic_fk_evaluates_to_the_numeric_fk(arm):
    import sympy as sp

    from rhino.model.symbolic import symbolic_fk

    sym = symbolic_fk(load_default_config().dh)
    q = [10.0, 40.0, -80.0, 20.0, 5.0]
    subs = {s: sp.rad(v) for s, v in zip(sym.joint_symbols, q, strict=True)}
    subs.update({sp.Symbol(k, real=True): v for k, v in sym.values.items()})
    numeric = [float(e.subs(subs)) for e in sym.position]
    assert numeric == pytest.approx(arm.fk(q).position_base_cm, abs=1e-9)
