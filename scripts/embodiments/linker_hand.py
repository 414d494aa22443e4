#!/usr/bin/env python3
"""Robot descriptions of the LinkerBot Linker hand (L20_8 as SignBot uses it, and the full L20).

Authored from the public reference tables (see ``embodiments/linker_hand/README.md`` for every
source and assumption); stdlib only, deterministic output. Run as a script to (re)write

    embodiments/linker_hand/linker_hand_right.urdf      L20_8, right, 15 active DoF
    embodiments/linker_hand/linker_hand_left.urdf       L20_8, left, 15 active DoF
    embodiments/linker_hand/linker_hand_l20_right.urdf  full L20, right, 16 DoF + 5 mimic joints

(``--check`` compares instead of writing and exits 1 when a file is stale).

Stable interface (imported by ``gen_h1.py`` and by the W1 generator)
-------------------------------------------------------------------
``l20_8_hand(side, joint_prefix, link_prefix, parent_link, mount_xyz, mount_rpy, palm_link,
mount_joint=None, collisions=True, capsules=True) -> (xml, info)``
    One SignBot L20_8 hand: the 21 movable joints of the L20_8 with ``thumb_joint0``,
    ``thumb_joint2`` and the four ``*_joint0`` abductions made ``fixed`` (at 0), so 15 active
    revolute joints. ``side`` is ``"right"`` or ``"left"`` (the left hand is LinkerBot's own left
    model, which is *not* an exact mirror of the right one; see the README).
    ``joint_prefix`` / ``link_prefix`` are prepended to every hand joint / finger link name
    (SignBot's H1: ``"L_"`` on the left, ``""`` on the right). Finger links are named
    ``{link_prefix}{finger}_Link{k}`` (capital "Link", as SignBot); the palm link is ``palm_link``.
    ``parent_link`` is the link the palm is fixed to with a fixed joint named ``mount_joint``
    (default ``f"{palm_link}_joint"``) whose origin is ``mount_xyz`` / ``mount_rpy`` (3 numbers
    or numeric strings each). With ``parent_link=None`` there is no mount joint and the palm is
    the root of the fragment (a standalone hand).
    ``xml`` is a fragment of ``<joint>``/``<link>`` elements to paste inside ``<robot>``: the mount
    joint first, then the palm and the hand tree depth first with the child joints of every link
    in joint-name order, so that signbot's canonical DoF order (depth first, document order)
    equals Isaac Gym's / Pinocchio's (children sorted by name). Place the fragment where the mount
    joint belongs among the other children of ``parent_link``.
    ``info`` is a dict with
        ``active_joints``   the 15 DoF joint names in canonical order (index 1-3, little 1-3,
                            middle 1-3, ring 1-3, thumb 1, 3, 4),
        ``fingertip_links`` [thumb, index, middle, ring, little] tip link names
                            (``thumb_Link5``, ``index_Link4``, ...; SignBot's retargeting tasks),
        ``palm_link``, ``mount_joint`` (None when standalone),
        ``mimic_joints``    {} for the L20_8,
        ``fixed_joints``    every fixed joint of the fragment, in document order,
        ``links``, ``joints`` every link / joint name of the fragment, in document order,
        ``mass``            total mass of the fragment's links [kg].

``l20_hand(...)`` — same signature and ``info`` keys — the full LinkerBot L20: all 21 movable
    joints revolute with the L20 ranges and 5 mimic joints (``thumb_joint4`` = ``thumb_joint3``,
    ``{index,middle,ring,little}_joint3`` = 1.06399 x ``*_joint2``); ``active_joints`` lists the 16
    independent DoF in canonical order and ``mimic_joints`` maps each mimic joint to
    ``(source, multiplier, offset)``.

``standalone_urdf(fragment_xml, robot_name, header) -> str`` wraps a fragment in a ``<robot>``.

Everything else in this file (names starting with ``_``, and the small XML helpers ``fmt``,
``link_xml``, ``joint_xml``, ``inertial_xml``, ``shape_xml``) may change.

Collision and visual geometry: LinkerBot's and SignBot's hands collide with STL meshes that are not
available to this project; every hand link therefore gets estimated primitives (a box for the
palm, capsules for the phalanges), sized from the joint origins. Visual = collision.
``collisions=False`` leaves all geometry out. ``<capsule>`` is a URDF 1.2 / urdf-rs / Isaac Gym
extension that urdfdom (ROS, pinocchio's geometry loader) and MuJoCo's URDF importer reject;
``capsules=False`` emits cylinders over the same segments for such consumers.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["l20_8_hand", "l20_hand", "standalone_urdf", "FINGERS"]

#: Finger names in SignBot's tip-link order (thumb, index, middle, ring, little).
FINGERS = ("thumb", "index", "middle", "ring", "little")

# ---------------------------------------------------------------------------------------------
# Source tables (tags LS = linker-bot/linkerhand-sim @ ae543a2,
# SB = qiaoguanren/Signbot @ d677fd8). Link names as in LS (lower-case "link"); renamed on output.
# Columns: joint | SignBot type | parent | child | origin xyz | origin rpy | axis | lower | upper |
#          effort | velocity. Numbers are kept as the published strings.
# ---------------------------------------------------------------------------------------------

# Right L20_8 (LS linker_hand_l20_8_right.urdf; SB linker_hand_right.urdf).
_L20_8_RIGHT = """
thumb_joint0  | fixed    | base_link   | thumb_link0  | -0.0025189 0.0050821 0.052292   | 0 0 0        | 1 0 0 | 0     | 1.57 | 100 | 1
thumb_joint1  | revolute | thumb_link0 | thumb_link1  | 0.024705 0.00083336 -0.00445    | 0 -0.15521 0 | 0 0 1 | -1.57 | 0    | 100 | 1
thumb_joint2  | fixed    | thumb_link1 | thumb_link2  | 0.011959 0.030795 0.0066455     | 0 0.15521 0  | 1 0 0 | 0     | 1.57 | 100 | 1
thumb_joint3  | revolute | thumb_link2 | thumb_link3  | -0.0011 0.044701 0.034112       | 0 0 0        | 1 0 0 | 0     | 1.57 | 100 | 1
thumb_joint4  | revolute | thumb_link3 | thumb_link4  | -0.01277 0.030981 0.015322      | 0 0 0        | 1 0 0 | 0     | 1.57 | 100 | 1
thumb_joint   | tip      | thumb_link4 | thumb_link5  | 0.0040253 0.030887 0.0073227    | 0 0 0        | -     | -     | -    | -   | -
index_joint0  | fixed    | base_link   | index_link0  | -0.028565 0.026698 0.15421      | 0 0 0        | 1 0 0 | -0.26 | 0.26 | 100 | 1
index_joint1  | revolute | index_link0 | index_link1  | 0.013815 0.0047959 0            | 0 0.016705 0 | 0 1 0 | 0     | 1.57 | 100 | 1
index_joint2  | revolute | index_link1 | index_link2  | -0.0041946 -0.0024865 0.044819  | 0 -0.016705 0| 0 1 0 | 0     | 1.57 | 100 | 1
index_joint3  | revolute | index_link2 | index_link3  | 0.0084126 0.0056405 0.03069     | 0 0 0        | 0 1 0 | 0     | 1.57 | 100 | 1
index_joint4  | tip      | index_link3 | index_link4  | -0.013709 -0.0073962 0.024981   | 0 0 0        | -     | -     | -    | -   | -
middle_joint0 | fixed    | base_link   | middle_link0 | -0.033299 0.0050984 0.1587      | 0 0 0        | 1 0 0 | -0.26 | 0.26 | 100 | 1
middle_joint1 | revolute | middle_link0| middle_link1 | 0.013815 0.0047959 0            | 0 0.12219 0  | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint2 | revolute | middle_link1| middle_link2 | -0.0088902 -0.0024865 0.044129  | 0 -0.12219 0 | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint3 | revolute | middle_link2| middle_link3 | 0.0084126 0.0056405 0.03069     | 0 0 0        | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint4 | tip      | middle_link3| middle_link4 | -0.013709 -0.0073962 0.024981   | 0 -0.15519 0 | -     | -     | -    | -   | -
ring_joint0   | fixed    | base_link   | ring_link0   | -0.030994 -0.016502 0.15421     | 0 0 0        | 1 0 0 | -0.26 | 0.26 | 100 | 1
ring_joint1   | revolute | ring_link0  | ring_link1   | 0.013815 0.0047959 0            | 0 0.12219 0  | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint2   | revolute | ring_link1  | ring_link2   | -0.0088902 -0.0024865 0.044129  | 0 -0.12219 0 | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint3   | revolute | ring_link2  | ring_link3   | 0.0084126 0.0056405 0.03069     | 0 0 0        | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint4   | tip      | ring_link3  | ring_link4   | -0.013709 -0.0073962 0.024981   | 0 0 0        | -     | -     | -    | -   | -
little_joint0 | fixed    | base_link   | little_link0 | -0.02737 -0.038102 0.14521      | 0 0 0        | 1 0 0 | -0.26 | 0.26 | 100 | 1
little_joint1 | revolute | little_link0| little_link1 | 0.013815 0.0047959 0            | 0 0.12219 0  | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint2 | revolute | little_link1| little_link2 | -0.0088902 -0.0024865 0.044129  | 0 -0.12219 0 | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint3 | revolute | little_link2| little_link3 | 0.0084126 0.0056405 0.03069     | 0 0 0        | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint4 | tip      | little_link3| little_link4 | -0.013709 -0.0073962 0.024981   | 0 -0.15519 0 | -     | -     | -    | -   | -
"""

# Left L20_8 (LS linker_hand_l20_8_left.urdf; SB linker_hand_left_glb.urdf, robot l20_8_l).
_L20_8_LEFT = """
thumb_joint0  | fixed    | base_link   | thumb_link0  | -0.0025188 -0.0050821 0.052292  | 0 0 0 | 1 0 0 | -1.57 | 0    | 100 | 1
thumb_joint1  | revolute | thumb_link0 | thumb_link1  | 0.024508 -0.00083332 -0.00845   | 0 0 0 | 0 0 1 | 0     | 1.57 | 100 | 1
thumb_joint2  | fixed    | thumb_link1 | thumb_link2  | 0.010985 -0.030795 0.012414     | 0 0 0 | 1 0 0 | -1    | 0    | 100 | 1
thumb_joint3  | revolute | thumb_link2 | thumb_link3  | -0.0010999 -0.044701 0.034112   | 0 0 0 | 1 0 0 | -1.57 | 0    | 100 | 1
thumb_joint4  | revolute | thumb_link3 | thumb_link4  | -0.01277 -0.030981 0.015322     | 0 0 0 | 1 0 0 | -1.57 | 0    | 100 | 1
thumb_joint5  | tip      | thumb_link4 | thumb_link5  | 0.0040254 -0.030887 0.0073227   | 0 0 0 | -     | -     | -    | -   | -
index_joint0  | fixed    | base_link   | index_link0  | -0.025865 -0.026698 0.15421     | 0 0 0 | 1 0 0 | -0.26 | 0.26 | 100 | 1
index_joint1  | revolute | index_link0 | index_link1  | 0.011115 -0.0047959 0           | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
index_joint2  | revolute | index_link1 | index_link2  | -0.0034454 0.0010465 0.044883   | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
index_joint3  | revolute | index_link2 | index_link3  | 0.0084126 -0.0012 0.03069       | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
index_joint4  | tip      | index_link3 | index_link4  | -0.013709 0.0063957 0.024981    | 0 0 0 | -     | -     | -    | -   | -
middle_joint0 | fixed    | base_link   | middle_link0 | -0.030599 -0.0050984 0.1587     | 0 0 0 | 1 0 0 | -0.26 | 0.26 | 100 | 1
middle_joint1 | revolute | middle_link0| middle_link1 | 0.011115 -0.0047959 0           | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint2 | revolute | middle_link1| middle_link2 | -0.0034454 0.0010465 0.044883   | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint3 | revolute | middle_link2| middle_link3 | 0.0084126 -0.0012 0.03069       | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
middle_joint4 | tip      | middle_link3| middle_link4 | -0.013709 0.0063957 0.024981    | 0 0 0 | -     | -     | -    | -   | -
ring_joint0   | fixed    | base_link   | ring_link0   | -0.028294 0.016502 0.15421      | 0 0 0 | 1 0 0 | -0.26 | 0.26 | 100 | 1
ring_joint1   | revolute | ring_link0  | ring_link1   | 0.011115 -0.0047959 0           | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint2   | revolute | ring_link1  | ring_link2   | -0.0034454 0.0010465 0.044883   | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint3   | revolute | ring_link2  | ring_link3   | 0.0084126 -0.0012 0.03069       | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
ring_joint4   | tip      | ring_link3  | ring_link4   | -0.013709 0.0063957 0.024981    | 0 0 0 | -     | -     | -    | -   | -
little_joint0 | fixed    | base_link   | little_link0 | -0.02467 0.038102 0.14521       | 0 0 0 | 1 0 0 | -0.26 | 0.26 | 100 | 1
little_joint1 | revolute | little_link0| little_link1 | 0.011115 -0.0047959 0           | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint2 | revolute | little_link1| little_link2 | -0.0034454 0.0010465 0.044883   | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint3 | revolute | little_link2| little_link3 | 0.0084126 -0.0012 0.03069       | 0 0 0 | 0 1 0 | 0     | 1.57 | 100 | 1
little_joint4 | tip      | little_link3| little_link4 | -0.013709 0.0063957 0.024981    | 0 0 0 | -     | -     | -    | -   | -
"""

# Full L20 (LS isaac_gym_urdf/l20/right): the L20's own axis, range and mimic per joint
# (origins are the L20_8's). Columns: joint | axis | lower | upper | mimic source | multiplier.
_L20_RIGHT = """
thumb_joint0  | 1 0 0  | -0.297 | 0.683 |              |
thumb_joint1  | 0 0 -1 | 0      | 1.78  |              |
thumb_joint2  | 1 0 0  | 0.00   | 0.87  |              |
thumb_joint3  | 1 0 0  | 0      | 1.29  |              |
thumb_joint4  | 1 0 0  | 0      | 1.29  | thumb_joint3 | 1
index_joint0  | 1 0 0  | -0.26  | 0.26  |              |
index_joint1  | 0 1 0  | 0      | 1.4   |              |
index_joint2  | 0 1 0  | 0      | 1.08  |              |
index_joint3  | 0 1 0  | 0      | 1.15  | index_joint2 | 1.06399
middle_joint0 | 1 0 0  | -0.26  | 0.26  |              |
middle_joint1 | 0 1 0  | 0      | 1.4   |              |
middle_joint2 | 0 1 0  | 0      | 1.08  |              |
middle_joint3 | 0 1 0  | 0      | 1.15  | middle_joint2 | 1.06399
ring_joint0   | 1 0 0  | -0.26  | 0.26  |              |
ring_joint1   | 0 1 0  | 0      | 1.4   |              |
ring_joint2   | 0 1 0  | 0      | 1.08  |              |
ring_joint3   | 0 1 0  | 0      | 1.15  | ring_joint2  | 1.06399
little_joint0 | 1 0 0  | -0.26  | 0.26  |              |
little_joint1 | 0 1 0  | 0      | 1.4   |              |
little_joint2 | 0 1 0  | 0      | 1.08  |              |
little_joint3 | 0 1 0  | 0      | 1.15  | little_joint2 | 1.06399
"""

# L20 left differences (LS isaac_gym_urdf/l20/left): thumb_joint0 axis -x; thumb_joint1 +z
# [0.122, 1.78]; thumb_joint2/3/4 axis -x, [0, 0.87] / [0, 1.29] / [0, 1.29]; fingers as the
# right L20.
_L20_LEFT_OVERRIDES = {
    "thumb_joint0": ("-1 0 0", "-0.297", "0.683"),
    "thumb_joint1": ("0 0 1", "0.122", "1.78"),
    "thumb_joint2": ("-1 0 0", "0", "0.87"),
    "thumb_joint3": ("-1 0 0", "0", "1.29"),
    "thumb_joint4": ("-1 0 0", "0", "1.29"),
}

# Link inertials (LS = SB). Columns: link | mass | CoM xyz | ixx | iyy | izz |
# ixy | ixz | iyz (inertia about the CoM, link axes).
_INERTIALS_RIGHT = """
base_link    | 0.123326285498226    | -0.0113061025809223 -0.0038055663763316 0.0873913681156815     | 0.000200721355311298 | 0.000118741818559205 | 0.000108127471443593 | 4.12865830580894E-07  | 9.96838692736699E-06  | -1.60977236510246E-06
thumb_link0  | 0.0027479816488629   | 0.0127888844148765 0.0025056143806629 0.00163117049187075      | 2.95789888830466E-07 | 9.81467672681152E-08 | 2.81862925103257E-07 | -1.62806813153186E-08 | -1.23982992650205E-08 | -1.15851428140925E-08
thumb_link1  | 0.00188085018053717  | -0.000388191376555297 0.0129264850793169 0.00568707091896595   | 3.37190409676322E-07 | 1.02097197789309E-07 | 2.70389112606704E-07 | -2.44853192939051E-08 | -1.66986066227112E-08 | -6.87898701823922E-08
thumb_link2  | 0.0205093549478      | -0.0106232125707746 0.0208041852381836 0.016156859517091       | 8.50818493763555E-06 | 3.61816733622113E-06 | 5.8216198025765E-06  | -5.11757638443829E-08 | -9.70723799181474E-09 | -2.69934670026822E-06
thumb_link3  | 0.00483279087902646  | -0.00937364418205199 0.011816387588453 0.00400538324195471     | 6.14074703600756E-07 | 3.38251586535654E-07 | 3.26767185043555E-07 | -4.40970850551354E-09 | -3.573213449819E-09   | -1.33217716193531E-07
thumb_link4  | 0.006570628325996    | 0.00305557998950846 0.010540033594138 0.00593691700779922      | 5.94014956818555E-07 | 1.85302094207181E-07 | 5.06856792722214E-07 | -8.72726738676585E-10 | -6.51049447742114E-10 | -8.54756626588977E-08
thumb_link5  | 1.5707963267949E-06  | -0.000999999999999997 5.55111512312578E-17 2.77555756156289E-17 | 1.96349540849362E-13 | 6.21773546022981E-13 | 6.21773546022981E-13 | 1.86043755941221E-27  | 1.2056040025351E-27   | -2.40741243048404E-35
index_link0  | 0.000858839135852862 | 0.00852427244361481 -5.4820016368029E-07 0.00224749563515203   | 3.48992863972832E-08 | 2.50587365413743E-08 | 4.06384392030603E-08 | 1.65137069150687E-13  | -4.85001209497507E-09 | 5.41402807974457E-14
index_link1  | 0.00458484125740416  | -0.00107024288897951 -0.00480727468681667 0.0231536655828075   | 7.09893176518845E-07 | 7.202693207552E-07   | 1.39125665986301E-07 | -8.94994956704343E-12 | 1.88968847883072E-08  | -1.57606303035954E-10
index_link2  | 0.00240934323183077  | 0.00281611035821514 -0.00237409676687409 0.0165997894729373    | 2.38074189088981E-07 | 1.83473133572104E-07 | 9.81838015555736E-08 | 9.33413961514399E-12  | -1.15487150581459E-08 | -9.68045561523977E-12
index_link3  | 0.00356154720467888  | -0.00677471322950168 -0.00820933237484531 0.00971464774484476  | 2.41602221543606E-07 | 2.43508466040559E-07 | 1.2162217329482E-07  | 3.51302583623892E-12  | 3.31630131872848E-08  | -4.5385928548178E-12
index_link4  | 1.5707963267949E-06  | 3.46944695195361E-18 -0.00100000000000001 1.53210777398272E-14 | 6.2177354602298E-13  | 1.96349540849362E-13 | 6.2177354602298E-13  | -2.25330238998127E-28 | 0                     | 6.5286020710778E-24
middle_link0 | 0.000858839135852863 | 0.00852427244361481 -5.47869302452986E-07 0.00224749563523274  | 3.48992863972833E-08 | 2.50587365413906E-08 | 4.06384392030441E-08 | 1.64423083008909E-13  | -4.85001209499935E-09 | 5.6433820501165E-14
middle_link1 | 0.00458483882014784  | -0.00350203271805096 -0.00480727416294215 0.0229122921831534   | 6.99608781774512E-07 | 7.20268846999361E-07 | 1.49409551348398E-07 | 7.65222110592338E-12  | 7.82372440962121E-08  | -1.57608571413076E-10
middle_link2 | 0.00240934323182869  | 0.00281611035822291 -0.00237409676645905 0.0165997894730083    | 2.38074190422488E-07 | 1.83473134975652E-07 | 9.81838016255365E-08 | 9.33413932975624E-12  | -1.15487156821823E-08 | -9.68045800582998E-12
middle_link3 | 0.00356154702314167  | -0.00677471325802806 -0.00820933242664802 0.00971464690384688  | 2.41602168601806E-07 | 2.43508442311359E-07 | 1.21622186227158E-07 | 3.51220400018944E-12  | 3.31630318851912E-08  | -4.56318261870862E-12
middle_link4 | 1.5707963267949E-06  | 0 -0.000999999999999999 0                                      | 6.2177354602298E-13  | 1.96349540849362E-13 | 6.2177354602298E-13  | 3.6090645323545E-28   | -6.31088724176809E-30 | 2.48023790234212E-27
ring_link0   | 0.000858839135852859 | 0.0085242724436148 -5.48200163687229E-07 0.002247495635152     | 3.48992863972832E-08 | 2.50587365413742E-08 | 4.06384392030601E-08 | 1.65137069250275E-13  | -4.85001209497508E-09 | 5.4140280954195E-14
ring_link1   | 0.00458483882014758  | -0.00350203271805002 -0.00480727416294221 0.0229122921831527   | 6.9960878169245E-07  | 7.20268843852331E-07 | 1.49409548283428E-07 | 7.65222169980857E-12  | 7.82372446624486E-08  | -1.57608571375533E-10
ring_link2   | 0.00240934323183324  | 0.00281611035815281 -0.00237409676653193 0.0165997894729898    | 2.3807419050145E-07  | 1.83473134972675E-07 | 9.81838015437648E-08 | 9.33413778908854E-12  | -1.15487153314715E-08 | -9.68045755081946E-12
ring_link3   | 0.00356154903205527  | -0.00677471636535022 -0.00820933458651695 0.00971465551785172  | 2.41602367867512E-07 | 2.43508642874659E-07 | 1.21622199757416E-07 | 3.49143851893484E-12  | 3.3163052565526E-08   | -4.49480948823195E-12
ring_link4   | 1.5707963267949E-06  | 0 -0.000999999999999997 1.53765888910584E-14                   | 6.2177354602298E-13  | 1.96349540849362E-13 | 6.2177354602298E-13  | -1.9914472310433E-28  | -1.20370621524202E-34 | 6.52842991017484E-24
little_link0 | 0.000858839135852863 | 0.00852427244361481 -5.47869302421761E-07 0.00224749563523269  | 3.48992863972833E-08 | 2.50587365413906E-08 | 4.0638439203044E-08  | 1.64423082970094E-13  | -4.85001209499933E-09 | 5.64338204517327E-14
little_link1 | 0.0045848388201481   | -0.00350203271805184 -0.00480727416294215 0.0229122921831543   | 6.99608781891238E-07 | 7.20268846173722E-07 | 1.49409550406033E-07 | 7.65222155116069E-12  | 7.82372438226304E-08  | -1.57608571385123E-10
little_link2 | 0.00240934323183291  | 0.00281611035821901 -0.00237409676645414 0.0165997894729828    | 2.38074189324229E-07 | 1.83473133774045E-07 | 9.8183801522304E-08  | 9.33413936794808E-12  | -1.15487151489112E-08 | -9.68045781839015E-12
little_link3 | 0.00356155185691266  | -0.00677471782061762 -0.00820933218971997 0.00971466112687147  | 2.41602632864327E-07 | 2.43508952275062E-07 | 1.21622281735752E-07 | 3.45735490646533E-12  | 3.31631270866061E-08  | -4.57284167436758E-12
little_link4 | 1.57079632679489E-06 | 0 -0.001 0                                                     | 6.21773546022976E-13 | 1.96349540849362E-13 | 6.21773546022976E-13 | 1.19902072861388E-28  | -6.31088724176809E-30 | 2.05474143236594E-27
"""

_INERTIALS_LEFT = """
base_link    | 0.116519983042262    | -0.0102819628820777 0.00352641851193297 0.0845625151460371       | 0.00019944210307509  | 0.000117228286374775 | 0.000108619139525183 | -7.05605431038632E-07 | 9.49122643259644E-06  | 1.03483331654002E-06
thumb_link0  | 0.00274800455467183  | 0.012788845174661 -0.00250559878805773 0.00163109877141342       | 2.95792392813721E-07 | 9.81491501739537E-08 | 2.81863306848207E-07 | 1.62810384545754E-08  | -1.23984593797188E-08 | 1.15849987920073E-08
thumb_link1  | 0.00188075940671965  | -0.00106504889667033 -0.012927050674077 0.00955894076219203      | 3.40676510335949E-07 | 1.02091139582549E-07 | 2.66867138572437E-07 | 1.35509929341513E-08  | -5.69505648876837E-09 | 7.17417344337338E-08
thumb_link2  | 0.0205071145290538   | -0.0106242248600186 -0.0208033821034288 0.016157542171647        | 8.50741595986471E-06 | 3.61783039629938E-06 | 5.82101723613586E-06 | 5.13839853450391E-08  | -9.48916013077135E-09 | 2.69972846254833E-06
thumb_link3  | 0.00483280693949485  | -0.0093736734679329 -0.0118164751838698 0.00400538635570426      | 6.14077937948021E-07 | 3.38252728462671E-07 | 3.26769226661329E-07 | 4.41097239264613E-09  | -3.5736559143174E-09  | 1.33218100240235E-07
thumb_link4  | 0.00657025745665106  | 0.0030560377626466 -0.0105400390647686 0.00593674130309291       | 5.93984229624015E-07 | 1.85296598190338E-07 | 5.0682843415754E-07  | 8.88862926035374E-10  | -6.67254732405914E-10 | 8.54877543904726E-08
thumb_link5  | 1.5707963267949E-06  | -0.000999999999998228 -1.88237025966487E-09 -7.70605801392321E-13 | 1.96349540850869E-13 | 6.21773546021472E-13 | 6.21773546022979E-13 | -8.00805494173519E-19 | -3.2783414214898E-22  | -6.17105257037281E-28
index_link0  | 0.000858838601128305 | 0.00582427470614546 5.50368080415309E-07 0.00224749650949407     | 3.48992698299602E-08 | 2.50587256484778E-08 | 4.06384245060269E-08 | -1.40954856587417E-13 | -4.85001741303822E-09 | -6.27354470289264E-14
index_link1  | 0.00458483524788528  | -0.000683355914575133 0.00480779595160377 0.0243017678581129     | 7.10362351117315E-07 | 7.2026634008211E-07  | 1.38653484523034E-07 | 9.32232025827648E-12  | 9.3530763161132E-09   | 1.54252194254467E-10
index_link2  | 0.00240942424543446  | 0.00281619330244812 0.00381383184692347 0.0165996182183856       | 2.38084076321758E-07 | 1.83480042446789E-07 | 9.81871447808043E-08 | -7.16794249475409E-12 | -1.15502254761236E-08 | 5.62453391231342E-12
index_link3  | 0.00356223440756339  | -0.00677506648331382 0.00520857447698495 0.00971673970841427     | 2.41702010826938E-07 | 2.43605815950697E-07 | 1.21622579392247E-07 | -5.73074148827138E-12 | 3.31881653745547E-08  | 3.73346320200855E-12
index_link4  | 1.57079632679489E-06 | 1.88221978281167E-09 -0.000999999999998197 -1.53765888910584E-14 | 6.21773546021469E-13 | 1.96349540850869E-13 | 6.21773546022976E-13 | 8.00741478540678E-19  | 1.22808373760624E-29  | -6.52465148254322E-24
middle_link0 | 0.000858838603161935 | 0.00582427468937505 5.60656395559578E-07 0.00224749643439595     | 3.4899270025391E-08  | 2.50587259127697E-08 | 4.06384246311439E-08 | -1.21073498698247E-13 | -4.85001786500724E-09 | -7.65837062795531E-14
middle_link1 | 0.00458483752917026  | -0.000683357717291517 0.00480779481168012 0.024301773306106      | 7.10362846233519E-07 | 7.20266830372008E-07 | 1.38653515053436E-07 | 9.34572253105422E-12  | 9.35317403724479E-09  | 1.54168199233612E-10
middle_link2 | 0.00240942424543835  | 0.00281619330244477 0.00381383184691594 0.0165996182183642       | 2.38084075700044E-07 | 1.83480041888284E-07 | 9.8187144844173E-08  | -7.16794259047487E-12 | -1.15502251455208E-08 | 5.6245336012395E-12
middle_link3 | 0.00356223461933983  | -0.00677506745733072 0.00520857432498567 0.00971674194247016     | 2.41702030721187E-07 | 2.43605860579951E-07 | 1.21622592125025E-07 | -5.73161074269106E-12 | 3.31881874512611E-08  | 3.72267732360627E-12
middle_link4 | 1.57079632679489E-06 | 1.88221978281167E-09 -0.000999999999998197 -1.53765888910584E-14 | 6.21773546021469E-13 | 1.96349540850869E-13 | 6.21773546022976E-13 | 8.00741478610988E-19  | 1.2282340926068E-29   | -6.52548378122148E-24
ring_link0   | 0.000858838603161936 | 0.00582427468937507 5.60656395504067E-07 0.00224749643439601     | 3.48992700253911E-08 | 2.50587259127699E-08 | 4.0638424631144E-08  | -1.21073498738629E-13 | -4.85001786500725E-09 | -7.65837063803544E-14
ring_link1   | 0.00458483722148334  | -0.000683358318393827 0.0048077950536014 0.0243017723141481      | 7.10362743671974E-07 | 7.20266705889107E-07 | 1.38653492039942E-07 | 9.34947184823574E-12  | 9.35323619268588E-09  | 1.54175118399794E-10
ring_link2   | 0.00240942424543208  | 0.00281619330245143 0.00381383184692152 0.0165996182184017       | 2.38084074803434E-07 | 1.83480040851795E-07 | 9.81871447040778E-08 | -7.16794254610578E-12 | -1.15502250134732E-08 | 5.62453383813714E-12
ring_link3   | 0.00356224087432475  | -0.00677505902660809 0.00520857164246757 0.00971671903636773     | 2.4170216452609E-07  | 2.43606043401954E-07 | 1.21622656355832E-07 | -5.69680408157273E-12 | 3.31883071764751E-08  | 3.64382773947614E-12
ring_link4   | 1.57079632679489E-06 | 1.88221977934222E-09 -0.000999999999998225 -1.53765888910584E-14 | 6.21773546021469E-13 | 1.96349540850869E-13 | 6.21773546022976E-13 | 8.00741478549953E-19  | 1.22804709224714E-29  | -6.52449275411388E-24
little_link0 | 0.000858838601128306 | 0.00582427470510147 5.60667605370435E-07 0.00224749650965381     | 3.48992698304468E-08 | 2.50587256480258E-08 | 4.06384245059924E-08 | -1.21006307549431E-13 | -4.85001741294204E-09 | -7.64517074797356E-14
little_link1 | 0.00458483722148321  | -0.000683358318394525 0.00480779505361396 0.0243017723141432     | 7.10362743708158E-07 | 7.20266710581344E-07 | 1.3865349669603E-07  | 9.34947196941945E-12  | 9.35323595443093E-09  | 1.54175118354606E-10
little_link2 | 0.00240942424544181  | 0.00281619330244208 0.00381383184691882 0.0165996182183428       | 2.3808407526343E-07  | 1.83480041333043E-07 | 9.81871447257061E-08 | -7.16794250733563E-12 | -1.1550225067878E-08  | 5.62453376024316E-12
little_link3 | 0.00356224402551602  | -0.00677506040423783 0.00520857144001198 0.00971672722898123     | 2.41702539339338E-07 | 2.4360638310237E-07  | 1.21622671153383E-07 | -5.71262968317265E-12 | 3.31883161328461E-08  | 3.64198152666006E-12
little_link4 | 1.57079632679489E-06 | 1.88221978281167E-09 -0.000999999999998211 -1.53488333154428E-14 | 6.21773546021469E-13 | 1.96349540850869E-13 | 6.21773546022976E-13 | 8.00741478549952E-19  | 1.22814444842727E-29  | -6.5249857565379E-24
"""

# ---------------------------------------------------------------------------------------------
# Estimated collision primitives (no meshes available). Capsule radii [m] per phalanx, chosen
# below half the 0.0216 m spacing of the finger bases so neighbouring fingers do not touch at the
# zero pose; the thumb metacarpal (thumb_link2, 20 g) is the thickest segment.
# ---------------------------------------------------------------------------------------------
_CAPSULE_RADIUS = {
    "thumb_link0": 0.006,
    "thumb_link1": 0.007,
    "thumb_link2": 0.011,
    "thumb_link3": 0.009,
    "thumb_link4": 0.008,
    "link0": 0.006,  # finger abduction knuckles (index/middle/ring/little)
    "link1": 0.0085,  # proximal phalanges
    "link2": 0.008,  # middle phalanges
    "link3": 0.0075,  # distal phalanges
}
#: Palm box thickness along the palm normal (x) [m], centred on the palm's centre of mass.
_PALM_THICKNESS = 0.032

# ---------------------------------------------------------------------------------------------
# Small XML helpers (shared with gen_h1.py; not part of the stable interface).
# ---------------------------------------------------------------------------------------------


def fmt(value) -> str:
    """A number for URDF: published strings verbatim (normalised), floats in shortest form."""
    if isinstance(value, str):
        s = value.strip().replace("\u2212", "-").replace("+", "")
        float(s)  # must be a number
        return "0" if float(s) == 0.0 else s
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"non-finite number {v}")
    v = round(v, 12)
    return "0" if v == 0.0 else repr(v)


def fmt3(values) -> str:
    """Three numbers (a sequence, or a whitespace-separated string) as 'x y z'."""
    if isinstance(values, str):
        values = values.split()
    values = list(values)
    if len(values) != 3:
        raise ValueError(f"expected 3 numbers, got {values!r}")
    return " ".join(fmt(v) for v in values)


def neg(s: str) -> str:
    """Negates a published numeric string without touching its digits."""
    s = fmt(s)
    if s == "0":
        return s
    return s[1:] if s.startswith("-") else "-" + s


def _vec(values) -> list[float]:
    if isinstance(values, str):
        values = values.split()
    return [float(v) for v in values]


def inertial_xml(mass, com, ixx, iyy, izz, ixy, ixz, iyz, indent="    ") -> str:
    return (
        f"{indent}<inertial>\n"
        f'{indent}  <origin xyz="{fmt3(com)}" rpy="0 0 0"/>\n'
        f'{indent}  <mass value="{fmt(mass)}"/>\n'
        f'{indent}  <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" '
        f'iyy="{fmt(iyy)}" iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>\n'
        f"{indent}</inertial>\n"
    )


def shape_xml(kind: str, geometry: str, xyz, rpy, indent="    ") -> str:
    """A <visual> or <collision> element; ``geometry`` is e.g. '<box size="1 2 3"/>'."""
    return (
        f"{indent}<{kind}>\n"
        f'{indent}  <origin xyz="{fmt3(xyz)}" rpy="{fmt3(rpy)}"/>\n'
        f"{indent}  <geometry>\n{indent}    {geometry}\n{indent}  </geometry>\n"
        f"{indent}</{kind}>\n"
    )


def link_xml(name: str, inertial: str = "", shapes=(), comment: str | None = None) -> str:
    """A <link>; ``shapes`` are (geometry, xyz, rpy) triples, emitted as visual and collision."""
    body = ""
    if comment:
        body += f"    <!-- {comment} -->\n"
    body += inertial
    for geometry, xyz, rpy in shapes:
        body += shape_xml("visual", geometry, xyz, rpy)
    for geometry, xyz, rpy in shapes:
        body += shape_xml("collision", geometry, xyz, rpy)
    if not body:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n{body}  </link>\n'


def joint_xml(name, kind, parent, child, xyz, rpy, axis=None, limit=None, mimic=None) -> str:
    """A <joint>; ``limit`` = (lower, upper, effort, velocity), ``mimic`` = (joint, mult, offset)."""
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <origin xyz="{fmt3(xyz)}" rpy="{fmt3(rpy)}"/>\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{fmt3(axis)}"/>\n'
    if limit is not None:
        lo, up, eff, vel = limit
        s += (
            f'    <limit lower="{fmt(lo)}" upper="{fmt(up)}" effort="{fmt(eff)}" '
            f'velocity="{fmt(vel)}"/>\n'
        )
    if mimic is not None:
        src, mult, off = mimic
        s += f'    <mimic joint="{src}" multiplier="{fmt(mult)}" offset="{fmt(off)}"/>\n'
    return s + "  </joint>\n"


def capsule_between(a, b, radius, shape="capsule"):
    """(geometry, xyz, rpy) of a capsule (or a cylinder) whose axis runs from point a to point b
    (link frame); the capsule's caps reach ``radius`` beyond a and b, a cylinder ends at them."""
    d = [b[i] - a[i] for i in range(3)]
    length = math.sqrt(sum(c * c for c in d))
    mid = [(a[i] + b[i]) / 2 for i in range(3)]
    # R = Rz(yaw) Ry(pitch) maps the capsule's z axis onto d.
    pitch = math.acos(max(-1.0, min(1.0, d[2] / length)))
    yaw = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 else 0.0
    geometry = f'<{shape} radius="{fmt(radius)}" length="{fmt(round(length, 6))}"/>'
    return geometry, [round(c, 6) for c in mid], [0.0, round(pitch, 6), round(yaw, 6)]


# ---------------------------------------------------------------------------------------------
# The hand
# ---------------------------------------------------------------------------------------------


def _rows(text: str) -> list[list[str]]:
    return [[c.strip() for c in line.split("|")] for line in text.strip().splitlines()]


def _joint_table(side: str) -> list[dict]:
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', not {side!r}")
    rows = _rows(_L20_8_RIGHT if side == "right" else _L20_8_LEFT)
    table = []
    for name, kind, parent, child, xyz, rpy, axis, lo, up, eff, vel in rows:
        table.append(
            {
                "name": name,
                "kind": kind,  # revolute | fixed (SignBot-fixed L20_8 DoF) | tip (fixed)
                "parent": parent,
                "child": child,
                "xyz": xyz,
                "rpy": rpy,
                "axis": None if axis == "-" else axis,
                "limit": None if lo == "-" else (lo, up, eff, vel),
                "mimic": None,
            }
        )
    return table


def _l20_table(side: str) -> list[dict]:
    """The L20: L20_8 origins, every non-tip joint revolute with the L20 axes/ranges/mimics."""
    table = _joint_table(side)
    l20 = {r[0]: r for r in _rows(_L20_RIGHT)}
    for j in table:
        if j["kind"] == "tip":
            continue
        _, axis, lo, up, src, mult = l20[j["name"]]
        if side == "left" and j["name"] in _L20_LEFT_OVERRIDES:
            axis, lo, up = _L20_LEFT_OVERRIDES[j["name"]]
        eff, vel = j["limit"][2], j["limit"][3]
        j.update(
            kind="revolute",
            axis=axis,
            limit=(lo, up, eff, vel),
            mimic=(src, mult, "0") if src else None,
        )
    return table


def _inertials(side: str) -> dict:
    rows = _rows(_INERTIALS_RIGHT if side == "right" else _INERTIALS_LEFT)
    return {r[0]: r[1:] for r in rows}


def _palm_box(table: list[dict], inertials: dict):
    """Palm box: from the wrist face (z = 0) to the lowest finger base, across all finger bases
    (plus one proximal radius each side), ``_PALM_THICKNESS`` thick, centred on the palm CoM in x."""
    bases = [_vec(j["xyz"]) for j in table if j["parent"] == "base_link" and j["name"][0] != "t"]
    ys = [b[1] for b in bases]
    top = min(b[2] for b in bases)
    margin = _CAPSULE_RADIUS["link1"]
    size = [_PALM_THICKNESS, max(ys) - min(ys) + 2 * margin, top]
    cx = _vec(inertials["base_link"][1])[0]
    centre = [cx, (max(ys) + min(ys)) / 2, top / 2]
    geometry = f'<box size="{fmt3([round(s, 6) for s in size])}"/>'
    return geometry, [round(c, 6) for c in centre], [0.0, 0.0, 0.0]


def _link_shapes(ls_name: str, table: list[dict], shape: str):
    """Estimated capsule of a phalanx: from the link origin (its joint) to its child joint; the
    distal segment ends one radius short of the tip frame so the surface ends at the tip."""
    children = [j for j in table if j["parent"] == ls_name]
    if not children:
        return []  # tip frames (thumb_link5, *_link4) have no geometry
    (child,) = children
    key = ls_name if ls_name.startswith("thumb") else ls_name.split("_")[1]
    r = _CAPSULE_RADIUS[key]
    b = _vec(child["xyz"])
    if child["kind"] == "tip":
        n = math.sqrt(sum(c * c for c in b))
        b = [c * (1 - r / n) for c in b]
    return [capsule_between([0.0, 0.0, 0.0], b, r, shape)]


def _build(table, side, joint_prefix, link_prefix, parent_link, mount_xyz, mount_rpy,
           palm_link, mount_joint, collisions, capsules, model):
    inertials = _inertials(side)

    def link_name(ls: str) -> str:
        if ls == "base_link":
            return palm_link
        finger, k = ls.split("_link")
        return f"{link_prefix}{finger}_Link{k}"

    children = {}
    for j in table:
        children.setdefault(j["parent"], []).append(j)
    for c in children.values():
        c.sort(key=lambda j: joint_prefix + j["name"])

    out = []
    info = {
        "model": model,
        "side": side,
        "palm_link": palm_link,
        "mount_joint": None,
        "active_joints": [],
        "mimic_joints": {},
        "fixed_joints": [],
        "fingertip_links": [],
        "links": [],
        "joints": [],
        "mass": 0.0,
    }
    if parent_link is not None:
        mount_joint = mount_joint or f"{palm_link}_joint"
        out.append(joint_xml(mount_joint, "fixed", parent_link, palm_link, mount_xyz, mount_rpy))
        info["mount_joint"] = mount_joint
        info["joints"].append(mount_joint)
        info["fixed_joints"].append(mount_joint)

    def visit(ls: str):
        name = link_name(ls)
        m = inertials[ls]
        inertial = inertial_xml(*m[:2], *m[2:8])
        shapes = []
        if collisions:
            if ls == "base_link":
                shapes = [_palm_box(table, inertials)]
            else:
                shapes = _link_shapes(ls, table, "capsule" if capsules else "cylinder")
        comment = None
        if ls == "base_link":
            geometry = "none" if not collisions else (
                f"estimated primitives (box palm, {'capsule' if capsules else 'cylinder'} "
                "phalanges); the vendor STL meshes are not available to this project"
            )
            comment = f"Linker {model} {side} palm. Geometry: {geometry}."
        out.append(link_xml(name, inertial, shapes, comment))
        info["links"].append(name)
        info["mass"] += float(m[0])
        for j in children.get(ls, []):
            jname = joint_prefix + j["name"]
            kind = "fixed" if j["kind"] in ("fixed", "tip") else "revolute"
            if kind == "fixed":
                # SignBot keeps the L20_8 axis/limits on its fixed joints; URDF ignores them there.
                out.append(joint_xml(jname, "fixed", name, link_name(j["child"]), j["xyz"], j["rpy"]))
                info["fixed_joints"].append(jname)
            else:
                mimic = None
                if j["mimic"]:
                    src, mult, off = j["mimic"]
                    mimic = (joint_prefix + src, mult, off)
                    info["mimic_joints"][jname] = (joint_prefix + src, float(mult), float(off))
                out.append(
                    joint_xml(jname, "revolute", name, link_name(j["child"]), j["xyz"], j["rpy"],
                              j["axis"], j["limit"], mimic)
                )
                if mimic is None:
                    info["active_joints"].append(jname)
            info["joints"].append(jname)
            visit(j["child"])

    visit("base_link")
    tips = {}
    for j in table:
        if j["kind"] == "tip":
            tips[j["name"].split("_")[0]] = link_name(j["child"])
    info["fingertip_links"] = [tips[f] for f in FINGERS]
    return "".join(out), info


def l20_8_hand(side: str, joint_prefix: str, link_prefix: str, parent_link: str | None,
               mount_xyz, mount_rpy, palm_link: str, mount_joint: str | None = None,
               collisions: bool = True, capsules: bool = True):
    """One SignBot Linker L20_8 hand (15 active DoF). See the module docstring."""
    return _build(_joint_table(side), side, joint_prefix, link_prefix, parent_link, mount_xyz,
                  mount_rpy, palm_link, mount_joint, collisions, capsules, "L20_8")


def l20_hand(side: str, joint_prefix: str, link_prefix: str, parent_link: str | None,
             mount_xyz, mount_rpy, palm_link: str, mount_joint: str | None = None,
             collisions: bool = True, capsules: bool = True):
    """The full Linker L20 (16 DoF + 5 mimic joints). See the module docstring."""
    return _build(_l20_table(side), side, joint_prefix, link_prefix, parent_link, mount_xyz,
                  mount_rpy, palm_link, mount_joint, collisions, capsules, "L20")


GENERATED = "Generated by scripts/embodiments/{script}. Do not edit; change the generator and rerun it."


def standalone_urdf(fragment_xml: str, robot_name: str, header: str) -> str:
    """Wraps a fragment in a complete URDF document; ``header`` becomes the leading comment."""
    header = header.replace("--", "-")
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- {header} -->\n"
        f'<robot name="{robot_name}">\n{fragment_xml}</robot>\n'
    )


def _hand_files() -> dict[str, str]:
    gen = GENERATED.format(script="linker_hand.py")
    files = {}
    for side in ("right", "left"):
        xml, info = l20_8_hand(side, "", "", None, None, None, "base_link")
        header = (
            f"{gen}\n     LinkerBot Linker L20_8 {side} hand as SignBot uses it: thumb_joint0, "
            "thumb_joint2 and the four *_joint0 abductions fixed at 0, 15 active joints.\n"
            "     Fixed base at the palm link base_link (+z wrist to fingers, +x palm normal, "
            f"+y toward the {'thumb' if side == 'right' else 'little finger'}).\n"
            "     Sources: LS linker-bot/linkerhand-sim @ ae543a2, SB "
            "qiaoguanren/Signbot @ d677fd8. Collision/visual: estimated primitives (no meshes)."
        )
        files[f"linker_hand_{side}.urdf"] = standalone_urdf(xml, f"linker_hand_l20_8_{side}", header)
    xml, info = l20_hand("right", "", "", None, None, None, "base_link")
    header = (
        f"{gen}\n     LinkerBot Linker L20 right hand with its 5 mimic joints (thumb_joint4 = "
        "thumb_joint3; *_joint3 = 1.06399 x *_joint2): 16 independent DoF.\n"
        "     Link names as the L20_8 files (capital Link). Sources: LS "
        "isaac_gym_urdf/l20/right (linkerhand-sim @ ae543a2). Collision/visual: estimated primitives "
        "(no meshes)."
    )
    files["linker_hand_l20_right.urdf"] = standalone_urdf(xml, "linker_hand_l20_right", header)
    return files


def write_or_check(files: dict[str, str], directory: Path, check: bool) -> int:
    stale = 0
    for name, text in files.items():
        path = directory / name
        if check:
            if not path.exists() or path.read_text() != text:
                print(f"stale: {path}", file=sys.stderr)
                stale += 1
        else:
            directory.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            print(f"wrote {path}")
    return 1 if stale else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args(argv)
    root = Path(__file__).resolve().parents[2]
    return write_or_check(_hand_files(), root / "embodiments" / "linker_hand", args.check)


if __name__ == "__main__":
    sys.exit(main())
