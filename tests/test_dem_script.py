"""Generated LIGGGHTS input: the right commands, in the right order."""
import math
import re

import pytest

from dem import cell, config, script
from rheo.core import scene

DATA = {
    "geometry": {"r_in": 6.22e-3, "r_out": 12.82e-3, "depth": 2.64e-3},
    "material": {"d": 0.44e-3, "rho_s": 1050.0},
    "loading": {"p": 2000.0, "U": 0.054},
    "model": {"name": "local", "mu_s": 0.26, "b": 1.38},
    "dem": {"duration": 0.5, "polydispersity": 0.2, "np": 2,
            "burst": {"interval": 1e-4, "length": 4.5e-3, "period": 0.1,
                      "slab": {"axis": "x", "lo": -0.5e-3, "hi": 0.5e-3}}},
}


@pytest.fixture(scope="module")
def built():
    sc = scene.parse(DATA, name="cell")
    cfg = config.parse_dem(sc)
    return sc, cfg, script.build(sc, cfg)


def lines(text):
    return [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]


def index(text, pattern):
    for i, ln in enumerate(lines(text)):
        if re.search(pattern, ln):
            return i
    raise AssertionError(f"{pattern!r} not in the script")


def test_contact_model_and_materials(built):
    _, cfg, inp = built
    m = inp.main
    assert "pair_style      gran model hooke/stiffness tangential history absolute_damping on" in m
    assert "newton          off" in m and "communicate     single vel yes" in m
    assert f"timestep        {cfg.dt:.6g}" in m
    assert cfg.dt <= 0.2 * cfg.t_c
    g = re.search(r"gamman_abs peratomtypepair 4 (.*)", m).group(1).split()
    assert float(g[0]) == pytest.approx(cfg.gamma_n["gg"], rel=1e-5)
    mu = [float(v) for v in re.search(r"coefficientFriction peratomtypepair 4 (.*)", m).group(1).split()]
    assert mu[0] == 0.1 and mu[1] == 0.1 and mu[2] == 0.0       # gap-gap, gap-wall, gap-base
    assert "check/timestep/gran" not in m                        # meaningless for hooke/stiffness


def test_rough_walls_built_by_lattice_and_set(built):
    _, cfg, inp = built
    m, c = inp.main, inp.cell
    assert f"lattice         fcc {math.sqrt(2) * cfg.d:.9g}" in m
    assert m.count("create_atoms    2 region strip_") == 2
    # both strips grouped before either is wrapped; new x and y from the old y only
    assert index(m, "group +outer region") < index(m, "set +group inner x")
    for ring in (c.inner, c.outer):
        assert re.search(rf"variable +x_{ring.name} atom {ring.R:.9g}\*cos\(2\*PI\*y/", m)
        assert re.search(rf"variable +y_{ring.name} atom {ring.R:.9g}\*sin\(2\*PI\*y/", m)
        assert ring.n_col % 2 == 0
    assert c.inner.R == pytest.approx(6.22e-3 - 0.22e-3)
    assert c.outer.R == pytest.approx(12.82e-3 + 0.22e-3)
    assert "neigh_modify    exclude type 2 2" in m
    assert re.search(r"fix spin inner move rotate 0.0 0.0 0.0 0.0 0.0 1.0 \S+ units box", m)
    period = float(re.search(r"move rotate .* 1.0 (\S+) units box", m).group(1))
    assert 2 * math.pi / period * 6.22e-3 == pytest.approx(0.054, rel=1e-6)
    assert "shell mkdir" not in m


def test_base_lid_and_servo_plate(built):
    _, cfg, inp = built
    m = inp.main
    assert re.search(r"fix base all wall/gran model hooke/stiffness .*primitive type 3 zplane 0.0 "
                     r"absolute_damping on", m)
    # bug workaround of 3.8.0: mesh fix in group gap, its wall/gran in group all
    assert re.search(r"fix plate gap mesh/surface/stress/servo file plate.stl type 3 ", m)
    assert re.search(r"fix lid all wall/gran .* mesh n_meshes 1 meshes plate absolute_damping on", m)
    assert f"ctrlPV force axis 0.0 0.0 1.0 target_val {-inp.cell.plate_force:.9g}" in m
    assert f"mode auto ratio {3 / cfg.kn:.6g}" in m
    area = math.pi * (inp.cell.plate_r_out ** 2 - inp.cell.plate_r_in ** 2)
    assert inp.cell.plate_force == pytest.approx(2000.0 * area)
    vmax = float(re.search(r"vel_max (\S+)", m).group(1))
    assert vmax < cfg.skin / (2 * cfg.dt)


def test_phases_in_order(built):
    _, cfg, inp = built
    m, sch = inp.main, inp.schedule
    order = [index(m, p) for p in (
        r"compute +pc all pair/gran/local pos id force",    # before the first run
        r"thermo_style +custom step atoms ke c_torque_in c_torque_out v_fplate v_zplate",
        r"thermo_modify",                                    # after thermo_style
        r"@rheo phase fill1", r"insert/pack .*region ins1", r"^run +\d+$",
        r"@rheo phase fill2", r"insert/pack .*region ins2",
        r"@rheo phase load", r"mesh/surface/stress/servo", r"write_restart +restart/loaded.restart",
        r"@rheo phase shear", r"move rotate", r"^dump +snap all custom", r"^restart ",
        r"@rheo phase done")]
    assert order == sorted(order)
    runs = [int(x) for x in re.findall(r"^run +(\d+)$", m, flags=re.M)]
    assert runs == [sch.fill, sch.fill, sch.load, sch.shear]
    assert sch.shear == round(cfg.duration / cfg.dt)
    assert f"restart         {sch.restart} restart/shear.*.restart" in m
    # insertion seeds are primes, two passes insert the requested number
    n = [int(x) for x in re.findall(r"particles_in_region (\d+)", m)]
    assert sum(n) == inp.cell.n_grains


def test_dumps(built):
    _, _, inp = built
    m, s0 = inp.main, inp.schedule.shear_start
    cols = ("id type x y z vx vy vz omegax omegay omegaz radius mass c_stress[1] c_stress[2] "
            "c_stress[3] c_stress[4] c_stress[5] c_stress[6]")
    assert f"snap/snap.*.dump {cols}" in m
    assert "compute         stress all stress/atom pair" in m
    assert re.search(r"dump +contacts all local \d+ contacts/contacts.\*.dump c_pc\[1\] .* c_pc\[12\]", m)
    assert ".gz" not in m                                   # LIGGGHTS 3.8 cannot gzip
    assert f"variable        snap_next equal {s0}+(floor((step-{s0})/" in m
    assert "dump_modify     snap every v_snap_next first yes" in m
    assert "region          slab block -0.0005 0.0005 INF INF INF INF units box" in m
    assert "dump_modify     burst every v_b_next region slab first yes" in m


def test_burst_schedule_formula(built):
    """Evaluate the b_next variables in Python: bursts every D for L, each P."""
    _, cfg, inp = built
    m = inp.main
    s0 = inp.schedule.shear_start
    D, L, P = cfg.steps(1e-4), cfg.steps(4.5e-3), cfg.steps(0.1)
    expr = {k: v for k, v in re.findall(r"variable +(b_\w+) equal (.+)", m)}

    def nxt(step):
        env = {"step": step, "floor": math.floor}
        for name in ("b_k", "b_w", "b_c"):
            env["v_" + name] = eval(expr[name], env)
        return eval(expr["b_next"].strip('"'), env)

    steps, s = [], s0
    steps.append(s)
    while s < s0 + 2 * P + 1:
        s = nxt(s)
        steps.append(s)
    first = [x for x in steps if x < s0 + P]
    assert first == list(range(s0, s0 + L + 1, D))
    assert steps[len(first)] == s0 + P
    assert nxt(s0 - 5) == s0
    assert nxt(s0 + 3) == s0 + D                            # off-grid (resume) -> grid


def test_resume_input(built):
    _, _, inp = built
    r = inp.resume("restart/shear.700000.restart")
    assert index(r, r"read_restart +restart/shear.700000.restart") < index(r, r"newton +off")
    assert index(r, "processors") < index(r, "read_restart")
    for must in (r"pair_style +gran model hooke/stiffness", r"property/global kn",
                 r"fix base all wall/gran", r"fix integr gap nve/sphere", r"fix grav all gravity",
                 r"fix plate gap mesh/surface/stress/servo", r"fix lid all wall/gran",
                 r"fix spin inner move rotate", r"compute +pc all pair/gran/local",
                 rf"^run +{inp.schedule.end} upto$"):
        index(r, must)
    assert "create_atoms" not in r and "insert/pack" not in r
    assert "first yes" not in r
    assert "first yes" in inp.resume("restart/loaded.restart", first=True)


def test_plate_stl(built):
    _, _, inp = built
    stl, c = inp.plate_stl, inp.cell
    assert stl.startswith("solid plate") and stl.rstrip().endswith("endsolid plate")
    assert stl.count("facet normal 0 0 1") == 2 * c.plate_segments
    xy = [tuple(map(float, v.split()[1:3])) for v in re.findall(r"vertex .*", stl)]
    r = sorted({round(math.hypot(x, y), 9) for x, y in xy})
    assert r == [pytest.approx(c.plate_r_in), pytest.approx(c.plate_r_out)]
    assert c.r_in < c.plate_r_in < c.plate_r_out < c.r_out
    assert c.plate_r_in - c.r_in < c.d_min                  # no grain fits past the lid


def test_processor_grid():
    assert cell.processor_grid(2) == (2, 1, 1)
    with pytest.raises(ValueError, match="np=5 is not allowed"):
        cell.processor_grid(5)


def test_gravity_off_keeps_fill_gravity():
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DATA.items()}
    data["dem"] = {"duration": 0.5, "gravity": False}
    sc = scene.parse(data)
    m = script.build(sc, config.parse_dem(sc)).main
    assert index(m, "fix grav all gravity") < index(m, "@rheo phase load") < index(m, "unfix +grav")
    assert "gravity" not in script.build(sc, config.parse_dem(sc)).resume("restart/x.restart")
