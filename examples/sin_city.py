"""graphs/sin_city.json in Nuke's idiom: Read -> SinCity -> DoubleContour -> Write.

Frank Miller's Sin City (Spindler et al., seed §4.2.1, Fig. 42-45). Another mode from the command
line, as with any knob: ``npr-comp script examples/sin_city.py -X write --set sincity.mode=silhouette``.
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "Frank Miller's Sin City (Spindler et al., seed §4.2.1, Fig. 42-45). The mode is a param: --set "
    "sincity.mode=silhouette | inverse_silhouette | foreground_shaded | shaded. Foreground from the "
    "header's npr:foregroundIds (or the foreground_ids knob); stylistic shadows: black on the foreground, "
    "inverted on the background; then double contours (thick white line, thin black outlines) around the "
    "foreground."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

nuke.createNode("Read", "name read file ../example_aovs/shot.####.exr")
sincity = nuke.createNode("SinCity", "name sincity mode foreground_shaded threshold 0.3 stylistic_shadows true")
contours = nuke.createNode("DoubleContour", "name contours white_width 4 black_width 1")
assert contours.input(0) is sincity
nuke.createNode("Write", "name write file ../out/sin_city.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
