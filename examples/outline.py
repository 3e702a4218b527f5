"""graphs/outline.json, written as a Nuke artist would: Read -> Outline -> Write.

Depth, normal and id lines over the beauty (seed §3.1, Fig. 10e): outer lines 2.5 px, inner ones
half as wide, thinning with distance from depth 6 to 21 (example_aovs' depth range; set
reduction_start / reduction_end to your footage's, fixed so widths do not flicker).

    npr-comp script examples/outline.py -X write -F 1-4     # render, like nuke -F 1-4 -X write
    npr-comp script examples/outline.py outline.json        # save the graph document
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "Read -> Outline -> Write: depth, normal and id lines over the beauty (seed §3.1, Fig. 10e). Outer lines "
    "(silhouettes) 2.5 px, inner lines (creases, id boundaries between objects) half as wide, both thinning "
    "to half width from depth 6 to depth 21 (Pencil+-style reduction, fixed world-space depths that span "
    "example_aovs' Z of 6.6-21, so widths do not flicker as objects move; set reduction_start/end to your own "
    "footage's depth range, or both to 0 for each frame's own range), drawn as smoothed anti-aliased "
    "polylines. Works on example_aovs, the OpenEXR Beachball sequence (depth in its own part, background "
    "Z = 0; Z 9-11, so its lines stay near full width) and Blender multilayer renders (ViewLayer.* names, "
    "sky depth 1e10; the fixture's Z of 7.9-27 fits these values)."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

# createNode connects input 0 to the selected node and selects the new one, as in Nuke.
nuke.createNode("Read", "name read file ../example_aovs/shot.####.exr")
nuke.createNode("Outline", "name outline width 2.5 depth_threshold 0.05 normal_threshold 40 "
                           "inner_scale 0.5 aa smooth reduction_min 0.5")
nuke.toNode("outline")["min_pixels"].setValue(6)   # drop edge specks of fewer than 6 pixels
# fixed reduction depths (world units): the same widths on every frame, whatever moves
nuke.toNode("outline")["reduction_start"].setValue(6.0)
nuke.toNode("outline")["reduction_end"].setValue(21.0)
nuke.createNode("Write", "name write file ../out/outline.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
