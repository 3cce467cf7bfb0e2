# %% [markdown]
# # Rockfall test 2 from Python: the tension-link transducer forces
#
# Runs `examples/scenarios/rockfall_test2.toml` (a 600 mm boulder into the 4 × 7 ring net,
# SPEC §4) through the `ringnet` package and draws the ten transducers' forces against time,
# as `docs/img/rockfall_test2_transducers.png`. Run it from the workspace root:
#
#     pip install ./python matplotlib
#     python examples/python/rockfall_test2_transducers.py [out.png]
#
# The cells (`# %%`) also run one by one in Jupyter or VS Code.

# %%
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ringnet  # noqa: E402

root = Path(__file__).resolve().parents[2]
sc = ringnet.load_scenario(root / "examples" / "scenarios" / "rockfall_test2.toml")
run = ringnet.run(sc, threads=2)
print(run)

# %% The ground-truth link forces, one column per transducer (`transducer_<id>_n`)
ts = run.timeseries
contact = run.summary["first_contact_s"]
links = [c for c in ts.columns if c.startswith("transducer_") and c.endswith("_n")]
fig, ax = plt.subplots(figsize=(9, 5))
for col in sorted(links, key=lambda c: int(c.split("_")[1])):
    ax.plot(ts["time_s"] - contact, ts[col] / 1e3, label=f"TL{int(col.split('_')[1]):02d}")
ax.set_xlim(-0.05, 0.4)
ax.set_xlabel("time since first contact (s)")
ax.set_ylabel("link force (kN)")
ax.set_title(f"Rockfall test 2: transducer forces (digest {run.digest})")
ax.legend(ncol=2, fontsize="small")
ax.grid(alpha=0.3)

# %% Peaks against the summary
peak = max(ts[c].max() for c in links)
# The time series holds means over each output interval; the summary's peak is the largest
# 1 ms mean, as a transducer sampled at 1 kHz sees it.
print(f"largest transducer force in the time series {peak / 1e3:.2f} kN "
      f"(summary, largest 1 ms mean: {run.summary['peak_transducer_force_n'] / 1e3:.2f} kN)")
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("rockfall_test2_transducers.png")
fig.savefig(out, dpi=120, bbox_inches="tight")
print(f"wrote {out}")
