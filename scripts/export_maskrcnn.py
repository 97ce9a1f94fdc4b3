#!/usr/bin/env python3
"""Run torchvision's Mask R-CNN over a TUM-layout sequence and write instamap's
predictions format (docs/formats.md):

  OUT/<stem>.json   {"classes": [...], "instances": [{"mask": "<stem>_<k>.png",
                     "class_probs": [...], "score": s}, ...]}
  OUT/<stem>_<k>.png  8-bit soft mask, round(255 p), p taken before the 0.5 threshold

class_probs is the softmax of the box head over all classes for the final
box (background first), not just the winning score.

  scripts/export_maskrcnn.py SEQUENCE --out DIR --checkpoint maskrcnn_coco.pth
  scripts/export_maskrcnn.py SEQUENCE --out DIR --random-weights   # smoke test

Live mode (--map): the detector and instamap's mapper run in one process,
each frame's detections go straight into instamap.Mapper (no files in
between), and --out receives the run folder `instamap run` would write:

  scripts/export_maskrcnn.py SEQUENCE --out RUN --checkpoint ... --map

It needs the instamap Python module (installed with the library, or
PYTHONPATH=build/release/python).

Debian 12: apt-get install python3-torchvision. The COCO checkpoint
(maskrcnn_resnet50_fpn_coco-bf2d0c1e.pth) is not downloaded by this script.
"""
import argparse
import json
import os
import sys


def fail(msg):
    print(f"export_maskrcnn: {msg}", file=sys.stderr)
    sys.exit(1)


def read_rgb_list(seq):
    """(stem, absolute rgb path) per frame, from associations.txt or rgb.txt."""
    for name, col in (("associations.txt", None), ("rgb.txt", 1)):
        path = os.path.join(seq, name)
        if not os.path.exists(path):
            continue
        frames = []
        with open(path) as f:
            for n, line in enumerate(f, 1):
                line = line.strip()
                if not line or line.startswith("#"):
                    continue
                parts = line.split()
                if col is None:  # either "t rgb t depth" or "t depth t rgb"
                    if len(parts) < 4:
                        fail(f"{path}:{n}: expected 4 columns")
                    rel = parts[1] if "rgb" in parts[1] else parts[3]
                else:
                    if len(parts) < 2:
                        fail(f"{path}:{n}: expected 2 columns")
                    rel = parts[1]
                stem = os.path.splitext(os.path.basename(rel))[0]
                frames.append((stem, os.path.join(seq, rel)))
        if not frames:
            fail(f"{path}: no frames")
        return frames
    fail(f"{seq}: neither associations.txt nor rgb.txt found")


def live_map(a, classes, detect):
    """Runs detector and mapper frame by frame; writes the run folder to a.out."""
    try:
        import instamap
    except ImportError as e:
        fail(f"{e} (install instamap, or set PYTHONPATH=build/release/python)")
    import torch

    try:
        seq = instamap.Sequence(a.sequence)
        if a.map_threads > 0:
            instamap.set_num_threads(a.map_threads)
        n = min(a.frames, len(seq)) if a.frames > 0 else len(seq)
        first = seq[0]
        mapper = instamap.Mapper(seq.camera, first.depth.shape[1], first.depth.shape[0], config=a.config,
                                 rgb_weight=a.rgb_weight, classes=classes, semantic=True)
        total = lost = 0
        with torch.no_grad():
            for i in range(n):
                frame = seq[i]
                dets = detect(frame.rgb)
                total += len(dets)
                lost += mapper.process_frame(frame, detections=dets).lost
        mapper.save(a.out, overwrite=a.overwrite)
    except ValueError as e:  # instamap.InputError included: one line naming the file or parameter
        fail(str(e))
    print(f"export_maskrcnn: mapped {n} frames ({lost} lost), {total} detections, "
          f"{len(mapper.instances())} instances -> {a.out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence", help="TUM-layout sequence folder")
    ap.add_argument("--out", required=True, help="predictions folder to write (created)")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--checkpoint", help="torchvision Mask R-CNN state dict (.pth)")
    src.add_argument("--random-weights", action="store_true", help="untrained network (for tests)")
    ap.add_argument("--classes", help="text file, one class name per line, background first (default: COCO)")
    ap.add_argument("--score-threshold", type=float, default=0.5, help="keep detections scoring at least this")
    ap.add_argument("--max-detections", type=int, default=100, help="per image")
    ap.add_argument("--min-size", type=int, default=800, help="shorter image side inside the network")
    ap.add_argument("--frames", type=int, default=0, help="first N frames only (0 = all)")
    ap.add_argument("--seed", type=int, default=0, help="seed for --random-weights")
    ap.add_argument("--threads", type=int, default=0, help="torch CPU threads (0 = default)")
    live = ap.add_argument_group("live mode (--map)")
    live.add_argument("--map", action="store_true",
                      help="map with instamap in this process; --out gets the run folder, not predictions")
    live.add_argument("--config", help="instamap parameters (JSON file, as instamap run --config)")
    live.add_argument("--rgb-weight", help="const:W, learned or learned:FILE (default: the config's)")
    live.add_argument("--map-threads", type=int, default=0, help="mapper OpenMP threads (0 = all cores)")
    live.add_argument("--overwrite", action="store_true", help="replace an earlier instamap run in --out")
    a = ap.parse_args()

    try:
        import numpy as np
        import torch
        import torchvision
        from PIL import Image
        from torchvision.models.detection import maskrcnn_resnet50_fpn
    except ImportError as e:
        fail(f"{e} (Debian: apt-get install python3-torchvision)")

    if a.threads > 0:
        torch.set_num_threads(a.threads)
    if a.classes:
        with open(a.classes) as f:
            classes = [l.strip() for l in f if l.strip()]
        if len(classes) < 2:
            fail(f"{a.classes}: needs background and at least one class")
    else:
        from torchvision.models.detection import MaskRCNN_ResNet50_FPN_Weights
        classes = list(MaskRCNN_ResNet50_FPN_Weights.COCO_V1.meta["categories"])
    classes[0] = "background"

    torch.manual_seed(a.seed)
    model = maskrcnn_resnet50_fpn(weights=None, weights_backbone=None, num_classes=len(classes),
                                  box_score_thresh=min(a.score_threshold, 0.05),
                                  box_detections_per_img=a.max_detections, min_size=a.min_size)
    if a.checkpoint:
        if not os.path.exists(a.checkpoint):
            fail(f"{a.checkpoint}: checkpoint not found")
        try:
            state = torch.load(a.checkpoint, map_location="cpu")
            model.load_state_dict(state.get("model", state) if isinstance(state, dict) else state)
        except Exception as e:  # noqa: BLE001 - report any load failure in one line
            fail(f"{a.checkpoint}: cannot load checkpoint: {str(e).splitlines()[0]}")
    model.eval()

    def detect(img):
        """(soft mask float32 HxW in [0, 1], class_probs, score) per kept detection."""
        x = torch.from_numpy(img).permute(2, 0, 1).float() / 255.0
        orig = [tuple(x.shape[-2:])]
        images, _ = model.transform([x])
        feats = model.backbone(images.tensors)
        proposals, _ = model.rpn(images, feats)
        dets, _ = model.roi_heads(feats, proposals, images.image_sizes)
        # Full class distribution of each final box: the box head's softmax.
        boxes = [d["boxes"] for d in dets]
        head = model.roi_heads.box_head(model.roi_heads.box_roi_pool(feats, boxes, images.image_sizes))
        logits, _ = model.roi_heads.box_predictor(head)
        probs = torch.softmax(logits.double(), dim=1)
        dets = model.transform.postprocess(dets, images.image_sizes, orig)[0]
        out = []
        for k in range(len(dets["scores"])):
            score = float(dets["scores"][k])
            if score < a.score_threshold:
                continue
            soft = dets["masks"][k, 0].clamp(0, 1).numpy().astype(np.float32)
            p = probs[k].numpy()
            p = p / p.sum()
            out.append((soft, [float(v) for v in p], score))
        return out

    if a.map:
        return live_map(a, classes, detect)

    frames = read_rgb_list(a.sequence)
    if a.frames > 0:
        frames = frames[: a.frames]
    os.makedirs(a.out, exist_ok=True)
    total = 0
    with torch.no_grad():
        for stem, path in frames:
            if not os.path.exists(path):
                fail(f"{path}: image not found")
            try:
                img = np.array(Image.open(path).convert("RGB"))
            except Exception as e:  # noqa: BLE001
                fail(f"{path}: cannot decode image: {e}")
            instances = []
            for soft, p, score in detect(img):
                name = f"{stem}_{len(instances)}.png"
                Image.fromarray(np.rint(soft * 255.0).astype(np.uint8)).save(os.path.join(a.out, name))
                instances.append({"mask": name, "class_probs": p, "score": score})
            with open(os.path.join(a.out, stem + ".json.tmp"), "w") as f:
                json.dump({"classes": classes, "instances": instances}, f)
            os.replace(os.path.join(a.out, stem + ".json.tmp"), os.path.join(a.out, stem + ".json"))
            total += len(instances)
    print(f"export_maskrcnn: {len(frames)} frames, {total} detections -> {a.out}")


if __name__ == "__main__":
    main()
