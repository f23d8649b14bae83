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
# # Lesson 11: Physical mapping -- soot and blackbody fire (slide 23)
#
# **What you will learn**
#
# * Planck's law and the colour of a temperature
# * an empirical transfer function against a physical mapping of the same plume
# * how the soot concentration sets the extinction, and how much soot a flame holds
#
# **Slides:** 23-24
#
# A transfer function is empirical: it assigns colours that need not mean
# anything physically (slide 24). A **physical mapping** derives the optical
# properties from the physics:
#
# * soot concentration (kg/m^3) to extinction: sigma_t = k_e rho, with
#   k_e ~ 8.7 m^2/g for flame soot;
# * temperature (K) to emitted light: a hot absorbing medium emits blackbody
#   radiation B(lambda, T) (Planck's law), seen as a colour through the CIE
#   colour-matching functions.
#
# The simulation field is the fire plume of lesson 1 (soot and temperature).

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import physical as P
from volkit import post
from volkit.acquire.simulation import plume_fields
from volkit.lesson import setup

lesson = setup("11_physical_mapping")

# %% [markdown]
# ## Planck's law and the colour of temperature

# %%
lam = np.linspace(300, 2500, 500)
fig, axes = plt.subplots(1, 2, figsize=(13, 3.8))
for T in (1000, 1500, 2000, 3000):
    axes[0].semilogy(lam, P.planck(lam, T), label=f"{T} K")
axes[0].axvspan(380, 780, color="gold", alpha=0.15, label="visible")
axes[0].set_xlabel("wavelength [nm]")
axes[0].set_ylabel("B [W / (sr m^2 nm)]")
axes[0].set_ylim(1e-6, None)
axes[0].legend(fontsize=8)
Ts = np.linspace(800, 12000, 400)
rgb = P.blackbody_rgb(Ts)
axes[1].imshow((rgb / rgb.max(axis=1, keepdims=True))[None], aspect="auto", extent=(Ts[0], Ts[-1], 0, 1))
axes[1].set_yticks([])
axes[1].set_xlabel("temperature [K] (each colour normalised to its brightest channel)")
axes[1].set_title("blackbody colour")
lesson.save(fig, "blackbody")

# %% [markdown]
# **Look for** the peak of Planck's curve moving to shorter wavelengths as the temperature rises (Wien's law),
# and the colour going from deep red through orange and white to a bluish white.

# %% [markdown]
# ## The plume: empirical versus physical mapping
#
# Left: the `fire` preset applied to the temperature. Middle and right: soot to
# extinction, temperature to blackbody emission, tone-mapped; on the right the
# soot also scatters sunlight and sky light (albedo 0.25, lesson 7). (The physical
# radiance spans many orders of magnitude: the red channel of B at 900 K is 2500 times
# dimmer than at 1300 K, at 600 K a billion times). The emission is scaled so the
# hottest point has radiance about 1.

# %%
n = lesson.size(40, 20)
fields = plume_fields(shape=(n, n, int(n * 1.4)), heat_release=100e3, seed=3)  # a 100 kW fire
temp = fields["temperature"]
scale = 1.0 / P.blackbody_rgb(temp.range[1]).max()  # the hottest point emits radiance ~1
print(f"temperature {temp.range[0]:.0f} - {temp.range[1]:.0f} K, soot up to {fields['soot'].range[1] * 1e3:.1f} g/m^3")
cam = Camera(eye=(0.0, -3.2, 0.75), target=(0, 0, 0.75), up=(0, 0, 1), fov=38)
size = lesson.image(200, 64)
empirical = Scene(temp, TransferFunction.preset("fire", domain=temp.range, density=3.0), cam)
img_e = volkit.render(empirical, size, size)
night = (0.004, 0.006, 0.015)  # a night sky, so the smoke's silhouette shows around the glowing core
physical = Scene(P.smoke_volume(fields), P.SmokeMaterial(emission_scale=scale), cam, background=night)
img_p = volkit.render(physical, size, size, classify=P.classify)
from volkit import light as L

daylight = Scene(physical.volume, physical.transfer, cam, background=(0.35, 0.42, 0.55),
                 lights=(L.DirectionalLight(direction=(0.3, 0.5, -1.0), irradiance=(3.0, 2.9, 2.7)),
                         L.AmbientLight(radiance=(0.25, 0.28, 0.35))))
img_d = volkit.render(daylight, size, size, classify=P.classify, shadow_step=0.03)
fig, axes = plt.subplots(1, 3, figsize=(14, 5))
axes[0].imshow(img_e.display)
axes[0].set_title("empirical: 'fire' transfer function on T")
axes[1].imshow(post.chain(post.exposure(4.0), post.reinhard, post.srgb)(img_p.radiance))
axes[1].set_title("physical, at night: only the hot core glows")
axes[2].imshow(post.chain(post.exposure(1.0), post.reinhard, post.srgb)(img_d.radiance))
axes[2].set_title("physical, in daylight: dark soot, scattering")
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "plume")

# %% [markdown]
# **Look for** the difference between colours chosen by hand and light computed from physics: at night only
# the hot core glows, in daylight the soot darkens and scatters.

# %% [markdown]
# ## How much soot?
#
# The mass extinction coefficient sets how opaque the smoke is: thin smoke
# shows the glowing core, thick smoke hides it behind its cooler, darker shell.
# Against a sky background the soot's absorption shows as well as its glow.

# %%
sky = (0.35, 0.42, 0.55)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.8))
for ax, k in zip(axes, (1e3, 8.7e3, 5e4)):
    sc = Scene(P.smoke_volume(fields), P.SmokeMaterial(mass_extinction=k, emission_scale=scale), cam, background=sky)
    img = volkit.render(sc, size, size, classify=P.classify)
    ax.imshow(post.chain(post.exposure(4.0), post.reinhard, post.srgb)(img.radiance))
    ax.set_title(f"k_e = {k / 1e3:g} m^2/g, mean T {img.transmittance.mean():.2f}")
    ax.set_axis_off()
lesson.save(fig, "soot")

# %% [markdown]
# **Look for** the flame growing opaque as the extinction per mass k_e rises: the mean transmittance in each
# title falls.

# %% [markdown]
# ## Exercise
#
# **Exercise 14** (`exercises/ex14_planck.py`): write Planck's law. It is graded
# against the Stefan-Boltzmann law and Wien's displacement law, which it must
# obey, and by the colour of the plume rendered with it.
