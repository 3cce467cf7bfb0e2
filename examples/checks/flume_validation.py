#!/usr/bin/env python3
"""Checks small-flume runs against SPEC section 6's published figures (docs/flume.md).

    python3 examples/checks/flume_validation.py out/flume_rigid out/flume_net1 ...

Each argument is the output folder of one `ringnet run` of a `small_flume` scenario. For every
run: the front velocity within 3.4 +- 0.6 m/s and the flow depth before impact within
11.7 +- 3.1 mm (one standard deviation of the experiments); for a net of Net I, II or III's
modulus, the final deflection f_max within +-20 % of 4.5, 14.0 or 17.5 cm. Prints one line per
check and exits with status 1 if any fails (or a run is incomplete), 0 otherwise. Plain
Python 3, no packages.
"""
import json
import os
import sys

FRONT = (3.4, 0.6)
DEPTH = (0.0117, 0.0031)
# Net modulus (Pa) -> published final deflection f_max (m).
F_MAX = {2.75e6: 0.045, 3.0e5: 0.140, 1.5e5: 0.175}


def modulus(run_dir, summary):
    """The net's modulus from the run's own copy of its scenario (scenario.toml), or None
    for no net."""
    if summary.get("barrier") != "net":
        return None
    import tomllib

    with open(os.path.join(run_dir, "scenario.toml"), "rb") as f:
        doc = tomllib.load(f)
    return float(doc["model"].get("barrier", {}).get("net", {}).get("modulus_pa", 2.75e6))


def main(dirs):
    failed = 0

    def check(name, ok, text):
        nonlocal failed
        failed += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {text}")

    for d in dirs:
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        name = s.get("scenario", d)
        check(name, bool(s.get("complete")), "run complete" if s.get("complete") else "run incomplete")
        v = s.get("front_velocity_mps")
        check(name, v is not None and abs(v - FRONT[0]) <= FRONT[1],
              f"front velocity {v} m/s, published {FRONT[0]} +- {FRONT[1]}")
        h = s.get("flow_depth_m")
        check(name, h is not None and abs(h - DEPTH[0]) <= DEPTH[1],
              f"flow depth {h} m, published {DEPTH[0]} +- {DEPTH[1]}")
        e = modulus(d, s)
        if e is not None:
            want = next((w for k, w in F_MAX.items() if abs(k - e) <= 1e-6 * k), None)
            f_max = s.get("barrier_deflection_m")
            if want is None:
                print(f"--   {name}: net modulus {e} Pa is none of Nets I-III: no f_max to check")
            else:
                check(name, f_max is not None and abs(f_max - want) <= 0.2 * want,
                      f"f_max {f_max} m, published {want} m +- 20 %")
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1:]))
