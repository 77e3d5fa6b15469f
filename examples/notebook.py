"""A notebook's worth of silo from Python: a small sweep over gravity at
D = 3, its analysis, and ln <s> against Gamma^0.5 with error bars (the
study's Fig. 2 in miniature), with the fit the analysis makes.

    pip install ./python matplotlib
    python examples/notebook.py OUT_DIR      # writes OUT_DIR/sweep/ and OUT_DIR/ln_s_vs_sqrt_gamma.png

In a notebook, run the cells without `matplotlib.use("Agg")`; the sweep
shows a progress bar and `silo.snapshot(...)` displays inline. The silo
here is tiny (50 grains, W = 8, a clog after 4000 quiet steps, 5
avalanches a series) so that the whole runs in well under a minute: its
numbers are illustrations, not the study's.
"""

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import silo  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/notebook")
out.mkdir(parents=True, exist_ok=True)

# %% A sweep over Gamma at D = 3 (run again, it skips the finished series).
gravities = [0.2, 0.5, 1, 1.9]
sweep = silo.sweep(
    outlets=[3],
    gravities=gravities,
    avalanches=5,
    seed=1,
    out=out / "sweep",
    **{"silo.grains": 50, "silo.width": 8.0, "protocol.clog_window": 4000},
)
print(sweep.table)

# %% Each series' avalanches are a DataFrame.
first = sweep.results()[0]
print(first)
print(first.avalanches[["replica", "index", "size", "duration_s", "flow_rate_per_s"]].head())

# %% The analysis: its tables are DataFrames.
analysis = sweep.analyze(min_avalanches=5, figures=False)
series = analysis.tables["series"].sort_values("gravity")
x = series["gravity"] ** 0.5
y = series["mean_size"].apply(math.log)
# The error of ln <s> from that of <s> (first order).
err = series["mean_size_sem"] / series["mean_size"]
print(series[["outlet", "gravity", "n", "mean_size", "mean_size_sem"]])

# %% ln <s> against Gamma^0.5, with the analysis' weighted fit ln <s> = a + b Gamma^0.5.
fig, ax = plt.subplots(figsize=(5, 4))
ax.errorbar(x, y, yerr=err, fmt="o", capsize=3, label="D = 3")
fit = analysis.tables["limit_sizes"]
if len(fit) and fit["a"].notna().all():
    a, b = float(fit["a"].iloc[0]), float(fit["b"].iloc[0])
    xs = [0, float(x.max())]
    ax.plot(xs, [a + b * v for v in xs], "--", label=f"fit: {a:.2f} {b:+.2f} $\\Gamma^{{0.5}}$")
ax.set_xlabel(r"$\Gamma^{0.5}$")
ax.set_ylabel(r"$\ln \langle s \rangle$")
ax.set_title("A tiny silo: 50 grains, W = 8, 5 avalanches a point")
ax.legend()
fig.tight_layout()
png = out / "ln_s_vs_sqrt_gamma.png"
fig.savefig(png, dpi=100)
print(f"wrote {png}")
