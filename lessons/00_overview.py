# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lesson 0: Volume rendering -- overview, applications, the pipeline
#
# **What you will learn**
#
# * where volume rendering is used: medicine, biology, simulation, entertainment, industry
# * the stages of the volume processing pipeline (slide 8) and the volkit module behind each
# * how to load a shipped scene and render it
# * how to swap a stage (reconstruction, classification, integrator) by name or for your own function
#
# **Slides:** 1-8, 12
#
# Volume rendering turns a 3-D field of values into an image (slides 1-12). It
# is used wherever data fills space: medicine (CT, MRI, PET, ultrasound), biology (light and
# electron microscopy),
# simulation (smoke, fluids, heat), entertainment (clouds, fire, fog) and
# industry (non-destructive testing).
#
# The **volume processing pipeline** (slide 8), and where each stage lives in
# volkit -- each a plain function you can replace with your own:
#
# | stage | slide | volkit | lesson |
# | --- | --- | --- | --- |
# | acquisition | 9, 14-17 | `volkit.acquire`, `volkit.load`, `volkit.grids` | 1 |
# | filtering | 10 | `volkit.filters` | 2 |
# | reconstruction | 18-20 | `volkit.reconstruct` | 3 |
# | mapping / classification | 11, 22-25 | `volkit.TransferFunction`, `volkit.classify`, `volkit.physical` | 4, 11 |
# | rendering (direct) | 28-42 | `volkit.march`, `volkit.light`, `volkit.accel`, `volkit.gpu` | 5-7, 10 |
# | rendering (indirect) | 11 | `volkit.iso` | 9 |
# | full light transport | 43-44 | `volkit.montecarlo` | 8 |
# | post-processing | 8 | `volkit.post` | 5, 11 |

# %%
import matplotlib.pyplot as plt

import volkit
from volkit.lesson import setup

lesson = setup("00_overview")

# %% [markdown]
# ## A gallery of the shipped scenes
#
# Every scene is a TOML file naming a volume source, a transfer function, a
# camera and (optionally) lights; `volkit scenes` lists them.

# %%
names = volkit.scene_names()
size = lesson.image(160, 48)
cols = 4
rows = (len(names) + cols - 1) // cols
fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.6 * rows))
for ax in axes.ravel():
    ax.set_axis_off()
for ax, name in zip(axes.ravel(), names):
    scene = volkit.load_scene(name)
    img = volkit.render(scene, size, size)
    ax.imshow(img.display)
    ax.set_title(f"{name}\n{scene.volume.shape}, {img.info['seconds']:.2f} s", fontsize=9)
fig.suptitle("volkit scene presets (CPU reference renderer)")
lesson.save(fig, "gallery")

# %% [markdown]
# **Look for** how different the presets look although one renderer draws them all: only the volume, the
# transfer function and the camera change. Each title gives the volume's shape and the render time.

# %% [markdown]
# ## The stages are arguments
#
# The same scene, four pipelines: swap the reconstruction filter, the
# classification order and the integrator by name -- or pass your own function.

# %%
scene = volkit.load_scene("marschner_lobb")
size = lesson.image(192, 64)
variants = [dict(), dict(reconstruct="nearest"), dict(classify="pre"), dict(march="left_riemann", step=0.1)]
fig, axes = plt.subplots(1, 4, figsize=(15, 4))
for ax, kw in zip(axes, variants):
    ax.imshow(volkit.render(scene, size, size, **kw).display)
    ax.set_title(", ".join(f"{k}={v}" for k, v in kw.items()) or "defaults", fontsize=9)
    ax.set_axis_off()
lesson.save(fig, "stages")

# %% [markdown]
# **Look for** what each swapped stage does to the same ripples: nearest reconstruction breaks the smooth
# rings into voxel blocks, pre-classification blurs them slightly, and left Riemann sums at a coarse step turn
# them into noisy bands.
