"""graphs/spawn.json in Nuke's idiom: Read -> Spawn -> Outline -> Write.

McFarlane's Spawn style (Spindler et al., seed §4.2.1, Fig. 46-47): soft cel shading with pseudo
edges and ramp cross-hatching in the darks, then thin inked outlines.

    npr-comp script examples/spawn.py -X write -F 1-4
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "McFarlane's Spawn style (Spindler et al., seed §4.2.1, Fig. 46-47): soft cel shading (solid bands and "
    "gradients in a high-resolution ramp) with pseudo edges (thin black ramp intervals) and ramp "
    "cross-hatching in the darks, over the albedo, then thin inked outlines."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

read = nuke.nodes.Read(name="read", file="../example_aovs/shot.####.exr")
read.setSelected(True)
spawn = nuke.createNode(
    "Spawn",
    "name spawn levels {0.2 0.48 0.76 1} gradient 0.4 pseudo_edges true edge_width 0.02 "
    "hatching cross hatch_lines 6 hatch_limit 0.45",
)
nuke.createNode("Outline", "name outline width 1.5 normal_threshold 30")
nuke.createNode("Write", "name write file ../out/spawn.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
