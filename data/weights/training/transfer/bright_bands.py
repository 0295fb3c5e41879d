# SCARED EPE per grey-level band of the left image, and the grey levels and disparities of the
# target domain's instruments and tissue (data/weights/README.md, "Where the real-image accuracy
# goes"). Paths of the machine it ran on; usage: python3 bright_bands.py PRED.pfm... [--domain DIR]
import glob, sys
import cv2
import numpy as np

SCARED = '../shared/data/scared_d1_k2_590x512'


def bands(pred_path):
    left = cv2.imread(SCARED + '/left.png')
    gt = cv2.imread(SCARED + '/disparity.tiff', -1).astype(np.float32)
    grey = cv2.cvtColor(left, cv2.COLOR_BGR2GRAY).astype(np.float32)
    valid = gt > 0
    pred = cv2.imread(pred_path, -1)
    err = np.abs(pred - gt)
    edges = [0, 40, 80, 120, 160, 256]
    per_band = ['%d-%d: %.2f' % (a, b, err[valid & (grey >= a) & (grey < b)].mean())
                for a, b in zip(edges[:-1], edges[1:])]
    near = 100 * ((pred > gt + 3) & valid).sum() / valid.sum()
    far = 100 * ((pred < gt - 3) & valid).sum() / valid.sum()
    print(pred_path, 'EPE %.3f' % err[valid].mean(), ' | '.join(per_band),
          ' >3 px too near %.1f%%, too far %.1f%%' % (near, far))


def domain(video_glob):
    inst, tissue, d_inst, d_tissue = [], [], [], []
    for video in sorted(glob.glob(video_glob)):
        for disp_path in sorted(glob.glob(video + '/disparity/*.pfm')):
            name = disp_path.split('/')[-1][:-4]
            grey = cv2.cvtColor(cv2.imread(f'{video}/left/{name}.png'), cv2.COLOR_BGR2GRAY)
            mask = cv2.imread(f'{video}/instrument/{name}.png', 0) > 0
            high = cv2.imread(f'{video}/highlight/{name}.png', 0) > 0
            disp = cv2.imread(disp_path, -1)
            inst.append(grey[mask]); d_inst.append(disp[mask])
            tissue.append(grey[~mask & ~high]); d_tissue.append(disp[~mask])
    inst, tissue = np.concatenate(inst).astype(float), np.concatenate(tissue).astype(float)
    print('instrument grey mean %.0f, share >= 160 %.2f; tissue grey mean %.0f, share >= 160 %.3f'
          % (inst.mean(), (inst >= 160).mean(), tissue.mean(), (tissue >= 160).mean()))
    print('disparity: instrument %.1f px, tissue %.1f px'
          % (np.concatenate(d_inst).mean(), np.concatenate(d_tissue).mean()))


if __name__ == '__main__':
    args = sys.argv[1:]
    if '--domain' in args:
        k = args.index('--domain'); domain(args[k + 1] + '/v*'); del args[k:k + 2]
    for path in args:
        bands(path)
