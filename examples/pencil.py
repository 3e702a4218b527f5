"""graphs/pencil.json in Nuke's idiom: Read -> Pencil -> Outline (measure only) -> ContourShake -> Write.

Pencil drawing (seed §4.1; Lake et al. 2000, Lee et al. 2006). The contours boil: ContourShake
draws new offsets every 2 frames, so render a range to see it.

    npr-comp script examples/pencil.py -X write -F 1-8
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "Pencil drawing (seed §4.1; Lake et al. 2000, Lee et al. 2006): Pencil hatches the surfaces with a tonal "
    "art map (eq 16 stroke accumulation, levels from N·L with the square-root adjustment, three rotated "
    "textures blended to follow the curvature direction) on procedural paper (eq 17 pencil-paper "
    "interaction); Outline only measures the contours (draw off); ContourShake redraws them three times "
    "through a shaken grid (eq 14-15), new offsets every 2 frames (line boil)."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

nuke.createNode("Read", "name read file ../example_aovs/shot.####.exr")
nuke.createNode("Pencil", "name pencil levels 7 direction curvature directions 3 background_hatching 0.35 seed 3")
# Outline with draw off only writes the line coverage into the 'lines' channel.
nuke.createNode("Outline", "name contours draw false width 1.5 inner_scale 0.7 channel lines")
shake = nuke.createNode("ContourShake", "name shake channel lines amplitude 1.5 period 90 randomness 0.5 copies 3")
shake["light"].setValue(0.95)
shake["seed"].setValue(3)
shake["boil"].setValue(2)                         # new offsets every 2 frames
shake["color"].setValue([0.1, 0.1, 0.12, 1.0])
nuke.createNode("Write", "name write file ../out/pencil.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
