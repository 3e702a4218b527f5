"""graphs/hellboy.json in Nuke's idiom: Read -> Hellboy -> Outline -> Write.

Mignola's Hellboy look (Brown 2007, seed §4.2.1 eq 23-24), built with ``nodes.<Op>`` and
explicit wiring (``inputs=[...]``, as ``nuke.nodes.Blur(inputs=[n])``).

    npr-comp script examples/hellboy.py -X write -F 1-4
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "Mignola's Hellboy look (Brown 2007, seed §4.2.1 eq 23-24): black below the intensity a = 0.3, else "
    "((i 0.5)^2 + 0.75) white; cast shadows inky black; ragged shadow-boundary lines where L.N crosses a; "
    "bold black outlines."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

read = nuke.nodes.Read(name="read", file="../example_aovs/shot.####.exr")
hellboy = nuke.nodes.Hellboy(name="hellboy", inputs=[read])
hellboy["threshold"].setValue(0.3)          # a of eq 23
hellboy["boundary_width"].setValue(2.5)     # pixels
hellboy["boundary_jitter"].setValue(0.6)
outline = nuke.nodes.Outline(name="outline", inputs=[hellboy], width=3, normal_threshold=45)
write = nuke.nodes.Write(name="write", file="../out/hellboy.####.png")
write.setInput(0, outline)

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
