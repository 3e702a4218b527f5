"""graphs/toon.json, written as a Nuke artist would: Read -> CelShade -> Outline -> Write.

Lake hard shading in three bands, then depth/normal/id outlines (seed §3.1, §3.2 Fig. 16).

    npr-comp script examples/toon.py -X write -F 1-4       # render, like nuke -F 1-4 -X write
    npr-comp script examples/toon.py toon.json             # save the graph document
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "The main job: Read -> CelShade -> Outline -> Write. Lake hard shading in three bands (max(L.N, 0) "
    "thresholds 0.2 and 0.6, colours from eq 4 times the albedo, cast shadows from the shadow matte, "
    "anti-aliased band edges), then depth/normal/id outlines (seed §3.1, §3.2 Fig. 16). Needs normals "
    "(and albedo, depth, ids, shadow.<light> when present); the light comes from the header's npr:lights."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

# Each createNode connects to the selected node, then becomes the selection.
nuke.createNode("Read", "name read file ../example_aovs/shot.####.exr")
nuke.createNode("CelShade", "name cel thresholds {0.2 0.6} filter aa")
nuke.createNode("Outline", "name outline width 2 depth_threshold 0.05 normal_threshold 40 color {0.02 0.02 0.03 1}")
nuke.createNode("Write", "name write file ../out/toon.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
