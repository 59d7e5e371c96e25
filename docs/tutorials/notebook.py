# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # rolldrake from Python
#
# A grasp of two discs by four fingers (Fig. 3(c) of Harada, Kaneko and Tsuji):
# its analysis, a map of one parameter, and a Drake run that moves the left disc,
# with the plot and the Meshcat replay shown here. Kept as a text file
# (jupytext); open it with `jupytext --to ipynb docs/tutorials/notebook.py`, or
# run it as a script. `tests/test_notebook.py` executes it.

# %%
import html

from IPython.display import HTML, Image, display

import rolldrake
from rolldrake.inputs.paths import resolve  # package://rolldrake/... -> the shipped file

grasp_file = resolve("package://rolldrake/grasps/fig3c.yaml")
report = rolldrake.analyze(rolldrake.load_grasp(grasp_file))
print(f"I_M = {report.I_M} (motion), I_I = {report.I_I} (internal forces), zeta = {', '.join(report.motion.zeta)}")
print(f"Conditions 1, 2, 3: {report.condition_1}, {report.condition_2}, {report.condition_3}")

# %% [markdown]
# ## A map of one parameter
# Where finger 1 may touch the left disc (Table I puts it at 225°): the
# conditions for 31 contact angles at friction 0.1 (every contact), on Dask.

# %%
table = rolldrake.map_conditions(
    {
        "grasp": str(grasp_file),
        "vary": {
            "finger_contacts[0].angle_deg": {"from": 150, "to": 300, "steps": 31},
            "friction": {"from": 0.1, "to": 0.1, "steps": 1},
        },
    },
    progress=False,
)
angle = table["finger_contacts[0].angle_deg"]
holds = angle[table["condition_3"] == True]  # noqa: E712 (a pandas mask)
print(f"{len(holds)} of {len(table)} angles satisfy Condition 3, from {holds.min():g} to {holds.max():g} deg")

# %% [markdown]
# ## A Drake run: the Fig. 6 move
# `rolldrake.track` is `rolldrake track`: the Fig. 6 scenario, here with a
# 2 mm move of `left.x` over the first second, 1.5 s in all.

# %%
run = rolldrake.track(moves={"left.x": 0.002}, duration=1.5)
print("failure:", run.failure)
print("final error [m or rad]:", ", ".join(f"{k} {v:+.1e}" for k, v in run.summary["final_error"].items()))
frame = run.frame()
frame[["zeta[left.x]", "zeta_d[left.x]"]].iloc[::20]

# %%
display(Image(filename=str(run.plot())))

# %% [markdown]
# The replay, recorded by Drake's Meshcat (use its Animation controls):

# %%
HTML(
    f'<div><iframe srcdoc="{html.escape(run.replay_html())}" width="100%" height="480" style="border:0"></iframe></div>'
)
