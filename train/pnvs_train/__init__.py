"""Training and ONNX export of the pnvs networks (PyTorch).

Modules: `data` (PNVS-format reader, panorama-aware augmentations), `splat` (differentiable
forward splatting, the same formula as pnvs-core), `nets` (G_D, G_L, G_F, the 2x upsampling conv,
G_S, the patch discriminator), `losses`, `train` (the two-stage schedule, command line),
`export` (ONNX files for tract).
"""
