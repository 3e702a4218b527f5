"""graphs/stylized_shadows.json in Nuke's idiom: Fig. 64 of the seed as a contact sheet.

DeCoro et al. 2007 stylized shadows (seed §4.3.3, eq 31): one Read, five StylizedShadow
variants of the sun's matte (each writes its S back into shadow.sun), each applied to the
sun's direct Lambert term by ApplyShadow, tiled by ContactSheet.

    npr-comp script examples/stylized_shadows.py -X write -F 1-4
"""

import sys

from npr_comp import script as nuke

nuke.root()["description"].setValue(
    "DeCoro et al. 2007 stylized shadows (seed §4.3.3, eq 31, Fig. 64) as a contact sheet: the sun's binary "
    "shadow matte turned into S = f(G_alpha * D) by StylizedShadow (signed L_p-averaged distance, p = 8, auto "
    "method), written back into shadow.sun, then applied to the sun's direct Lambert term by ApplyShadow (eq 31: "
    "albedo (ambient + E max(N.L, 0) S / pi)). Panels: original (S = the matte), inflation (i = 6 px: the shadow "
    "grows), brightness (b = 0.55: lighter shadow), softness (s = 10 px: a wide penumbra inside the boundary), "
    "abstraction (alpha = 6 px: simplified shapes). Needs shadow.<light>, normals and albedo."
)
# Knob pixel sizes (line widths, radii) are those of a 270-line frame (example_aovs); they scale with the frame.
nuke.root()["reference_height"].setValue(270)

read = nuke.nodes.Read(name="read", file="../example_aovs/shot.####.exr")

# one knob changed per panel, as in the figure (pixels for inflation, softness, abstraction)
panels = {"original": {}, "inflation": {"inflation": 6.0}, "brightness": {"brightness": 0.55},
          "softness": {"softness": 10.0}, "abstraction": {"abstraction": 6.0}}
stylized = {name: nuke.nodes.StylizedShadow(name=name, inputs=[read], **knobs) for name, knobs in panels.items()}
lit = [nuke.nodes.ApplyShadow(name=f"lit_{name}", inputs=[node], mode="direct") for name, node in stylized.items()]

sheet = nuke.nodes.ContactSheet(name="sheet", inputs=lit, columns=5, gap=6,
                                labels=["Original", "Inflation", "Brightness", "Softness", "Abstraction"])
write = nuke.nodes.Write(name="write", inputs=[sheet], file="../out/stylized_shadows.####.png")

if __name__ == "__main__" and len(sys.argv) > 1:
    nuke.save(sys.argv[1])
