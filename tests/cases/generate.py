#!/usr/bin/env python3
# Writes the case-file corpus: tests/cases/good/*.toml must validate; each
# tests/cases/bad/*.toml changes one thing and names the expected message and line.
# Run from tests/cases: python3 generate.py
import os, re
BASE = '''name = "base"
description = "a valid case that each bad case changes in one place"

[geometry]
kind = "free"

[particles]
density = 2000.0

[particles.size]
kind = "uniform"
d_min = 1.5e-3
d_max = 3.0e-3

[contact.normal]
stiffness = 120.0
damping = 0.5e-3

[contact.tangential]
stiffness = 0.0
damping = 0.5e-3
friction = 0.01

[contact.bridge]
law = "willett"
surface_tension = 0.02
contact_angle_deg = 20.0
volume = "14 nl"

[time]
step = "1e-5 s"
duration = 1.0
'''
def sub(old, new, text=BASE):
    assert old in text, old
    return text.replace(old, new, 1)
# (name, text, expected substring, marker text whose line is expected)
bad = [
 ("unknown-field", sub("damping = 0.5e-3\n\n[contact.tangential]", "damping = 0.5e-3\nstifness = 1.0\n\n[contact.tangential]"), "unknown field `stifness`", "stifness = 1.0"),
 ("missing-field", sub("stiffness = 120.0\ndamping = 0.5e-3\n", "stiffness = 120.0\n"), "missing field `damping`", "[contact.normal]"),
 ("wrong-type", sub("stiffness = 120.0", 'stiffness = "stiff"'), "expected a number", 'stiffness = "stiff"'),
 ("negative-stiffness", sub("stiffness = 120.0", "stiffness = -120.0"), "normal stiffness must be a positive number", "stiffness = -120.0"),
 ("zero-stiffness", sub("stiffness = 120.0", "stiffness = 0.0"), "normal stiffness must be a positive number", "stiffness = 0.0\ndamping = 0.5e-3\n\n[contact.tangential]"),
 ("zero-density", sub("density = 2000.0", "density = 0.0"), "density must be a positive number", "density = 0.0"),
 ("negative-diameter", sub("d_min = 1.5e-3", "d_min = -1.5e-3"), "d_min must be a positive number", "d_min = -1.5e-3"),
 ("dmin-above-dmax", sub("d_min = 1.5e-3", "d_min = 4.0e-3"), "d_min must not exceed d_max", "d_min = 4.0e-3"),
 ("contact-angle-90", sub("contact_angle_deg = 20.0", "contact_angle_deg = 90.0"), "contact angle must lie in [0, 90) degrees", "contact_angle_deg = 90.0"),
 ("contact-angle-negative", sub("contact_angle_deg = 20.0", "contact_angle_deg = -5.0"), "contact angle must lie in [0, 90) degrees", "contact_angle_deg = -5.0"),
 ("negative-volume", sub('volume = "14 nl"', 'volume = "-1 nl"'), "bridge volume must be zero or positive", 'volume = "-1 nl"'),
 ("volume-without-unit", sub('volume = "14 nl"', 'volume = "14"'), "has no unit", 'volume = "14"'),
 ("volume-unknown-unit", sub('volume = "14 nl"', 'volume = "14 gallons"'), "unknown volume unit `gallons`", 'volume = "14 gallons"'),
 ("volume-as-number", sub('volume = "14 nl"', 'volume = 14'), "invalid type", 'volume = 14'),
 ("sector-not-divisor", sub('kind = "free"', 'kind = "free"\nsector_angle_deg = 25.0'), "sector angle must divide 360 degrees", "sector_angle_deg = 25.0"),
 ("zero-step", sub('step = "1e-5 s"', 'step = "0 s"'), "time step must be positive", 'step = "0 s"'),
 ("negative-step", sub('step = "1e-5 s"', 'step = "-1e-5 s"'), "time step must be positive", 'step = "-1e-5 s"'),
 ("step-above-tc-tenth", sub('step = "1e-5 s"', 'step = "1e-3 s"'), "above t_c/10", 'step = "1e-3 s"'),
 ("step-without-unit", sub('step = "1e-5 s"', 'step = "1e-5"'), "has no unit", 'step = "1e-5"'),
 ("unknown-geometry", sub('kind = "free"', 'kind = "cylinder"'), "unknown variant `cylinder`", 'kind = "cylinder"'),
 ("unknown-bridge-law", sub('law = "willett"', 'law = "rabinovich"'), "unknown variant `rabinovich`", 'law = "rabinovich"'),
 ("negative-friction", sub("friction = 0.01", "friction = -0.1"), "friction coefficient must be zero or positive", "friction = -0.1"),
 ("negative-duration", sub("duration = 1.0", "duration = -1.0"), "duration must be zero or positive", "duration = -1.0"),
 ("toml-syntax", sub("density = 2000.0", "density = = 2000.0"), "invalid TOML", "density = = 2000.0"),
 ("bins-length-mismatch", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', 'kind = "bins"\ndiameters = [1.5e-3, 2.0e-3, 3.0e-3]\nfractions = [0.5, 0.5]'), "one fraction per diameter expected", "fractions = [0.5, 0.5]"),
 ("bins-zero-diameter", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', 'kind = "bins"\ndiameters = [1.5e-3, 0.0]\nfractions = [0.5, 0.5]'), "diameter must be a positive number", "diameters = [1.5e-3, 0.0]"),
 ("shear-cell-radii-order", sub('kind = "free"', '''kind = "shear_cell"
inner_radius = 0.0147
outer_radius = 0.110
split_radius = 0.2
rotation_frequency = 0.01
sector_angle_deg = 30.0
fill_height = 0.039
wall_thickness = 0.00242
insert_layer_height = 0.036
insert_packing_fraction = 0.66'''), "radii must satisfy inner < split < outer", "split_radius = 0.2"),
 ("shear-cell-sector", sub('kind = "free"', '''kind = "shear_cell"
inner_radius = 0.0147
outer_radius = 0.110
split_radius = 0.085
rotation_frequency = 0.01
sector_angle_deg = 7.0
fill_height = 0.039
wall_thickness = 0.00242
insert_layer_height = 0.036
insert_packing_fraction = 0.66'''), "sector angle must divide 360 degrees", "sector_angle_deg = 7.0"),
 ("explicit-duplicate-id", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', '''kind = "explicit"

[[particles.list]]
id = 1
diameter = 2.2e-3
position = [0.0, 0.0, 0.0]

[[particles.list]]
id = 1
diameter = 2.2e-3
position = [0.01, 0.0, 0.0]'''), "id 1 is used twice", "id = 1\ndiameter = 2.2e-3\nposition = [0.01"),
 ("explicit-negative-diameter", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', '''kind = "explicit"

[[particles.list]]
id = 1
diameter = 2.2e-3
position = [0.0, 0.0, 0.0]

[[particles.list]]
id = 2
diameter = -2.2e-3
position = [0.01, 0.0, 0.0]'''), "diameter must be a positive number", "diameter = -2.2e-3"),
 ("explicit-without-list", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', 'kind = "explicit"'), "needs at least one [[particles.list]] entry", "[particles]"),
 ("name-with-newline", sub('name = "base"', 'name = "a\\nshell touch FILE"'), "must be 1 to 64 ASCII letters", 'name = "a\\nshell'),
 ("name-with-path", sub('name = "base"', 'name = "../../etc/x"'), "must be 1 to 64 ASCII letters", 'name = "../../etc/x"'),
 ("name-with-quote", sub('name = "base"', 'name = "x\'; rm -rf ~"'), "must be 1 to 64 ASCII letters", 'name = "x\';'),
 ("omega-without-prescribed", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', '''kind = "explicit"

[[particles.list]]
id = 1
diameter = 2.2e-3
position = [0.0, 0.0, 0.0]
omega_z = 1.0'''), 'omega_z needs motion = "prescribed"', "omega_z = 1.0"),
]
SHEAR = sub('kind = "free"', '''kind = "shear_cell"
inner_radius = 0.0147
outer_radius = 0.110
split_radius = 0.085
rotation_frequency = 0.01
sector_angle_deg = 30.0
fill_height = 0.039
wall_thickness = 0.00242
insert_layer_height = 0.036
insert_packing_fraction = 0.66''')
def shear(old, new):
    return sub(old, new, SHEAR)
# Physical plausibility (harness/src/case/limits.rs): each beyond one limit.
bad += [
 ("volume-larger-than-particle", sub('volume = "14 nl"', 'volume = "14 ml"'), "larger than the smallest particle", 'volume = "14 ml"'),
 ("gravity-huge", BASE + '\n[run]\ngravity = [0.0, 0.0, -1e300]\n', "gravity of 1e300 m/s^2 is implausible", "gravity = [0.0, 0.0, -1e300]"),
 ("step-tiny", sub('step = "1e-5 s"', 'step = "1e-300 s"'), "expected at least 1e-5 t_c", 'step = "1e-300 s"'),
 ("duration-too-many-steps", sub("duration = 1.0", "duration = 1e300"), "steps: expected at most 1e10", "duration = 1e300"),
 ("interval-below-step", BASE + '\n[output]\ninterval = 1e-300\n', "shorter than the time step", "interval = 1e-300"),
 ("skin-huge", BASE + '\n[run]\nskin = 1e3\n', "Verlet skin 1000.0 m is larger than the largest particle", "skin = 1e3"),
 ("surface-tension-huge", sub("surface_tension = 0.02", "surface_tension = 1e300"), "surface tension 1e300 N/m is implausible", "surface_tension = 1e300"),
 ("damping-overdamped", sub("damping = 0.5e-3\n\n[contact.tangential]", "damping = 10.0\n\n[contact.tangential]"), "overdamps the smallest pair", "damping = 10.0"),
 ("shear-cell-sector-narrow", shear("sector_angle_deg = 30.0", "sector_angle_deg = 1.0"), "narrower than the interaction range", "sector_angle_deg = 1.0"),
 ("shear-cell-wall-thin", shear("wall_thickness = 0.00242", "wall_thickness = 1e-9"), "thinner than one particle", "wall_thickness = 1e-9"),
 ("shear-cell-inner-in-wall", shear("inner_radius = 0.0147", "inner_radius = 0.002"), "leaves no room for its wall layer", "inner_radius = 0.002"),
 ("shear-cell-fill-thin", shear("fill_height = 0.039", "fill_height = 1e-9"), "the fill of 1e-9 m is thinner than one particle", "fill_height = 1e-9"),
 ("shear-cell-rotation-fast", shear("rotation_frequency = 0.01", "rotation_frequency = 1e6"), "the rotating wall moves", "rotation_frequency = 1e6"),
 ("shear-cell-gravity-up", SHEAR + '\n[run]\ngravity = [0.0, 0.0, 9.81]\n', "under gravity along -z", "gravity = [0.0, 0.0, 9.81]"),
 ("shear-cell-soft-for-weight", shear("density = 2000.0", "density = 1e12"), "too soft for the bed's weight", "stiffness = 120.0"),
]
good = [
 ("base", BASE),
 ("shear-cell", SHEAR),
 ("step-of-contact-time", sub('step = "1e-5 s"', 'step = "0.02 t_c"\ntc_diameter = 2.2e-3')),
 ("volume-in-m3", sub('volume = "14 nl"', 'volume = "1.4e-11 m^3"\nradius = "reduced"')),
 ("dry", sub('law = "willett"\nsurface_tension = 0.02\ncontact_angle_deg = 20.0\nvolume = "14 nl"', 'law = "none"')),
 ("zero-volume", sub('volume = "14 nl"', 'volume = "0 nl"')),
 ("sector-30", sub('kind = "free"', 'kind = "free"\nsector_angle_deg = 30.0')),
 ("bins", sub('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', 'kind = "bins"\ndiameters = [1.5e-3, 2.2e-3, 3.0e-3]\nfractions = [1.0, 2.0, 1.0]')),
 ("plane-explicit", sub('kind = "free"', 'kind = "plane"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 2.0]').replace('kind = "uniform"\nd_min = 1.5e-3\nd_max = 3.0e-3', '''kind = "explicit"

[[particles.list]]
id = 7
diameter = 2.2e-3
position = [0.0, 0.0, 0.002]
velocity = [0.01, 0.0, -0.05]
spin = [0.0, 3.0, 0.0]

[[particles.list]]
id = 8
diameter = 2.2e-3
position = [0.005, 0.0, 0.0011]
motion = "fixed"''')),
 ("periodic-box", sub('kind = "free"', 'kind = "periodic_box"\nlx = 0.02\nly = 0.02\nheight = 0.02') + '\n[particles]\n'.replace('[particles]\n','') ),
]
for f in os.listdir('bad'): os.remove(os.path.join('bad', f))
for f in os.listdir('good'): os.remove(os.path.join('good', f))
for name, text, expect, marker in bad:
    body = text
    idx = body.index(marker)
    header = f"# expect: {expect}\n"
    line = body[:idx].count("\n") + 1 + 2  # two header lines
    header += f"# line: {line}\n"
    open(f"bad/{name}.toml", "w").write(header + body)
for name, text in good:
    open(f"good/{name}.toml", "w").write(text)
print(len(bad), "bad", len(good), "good")
