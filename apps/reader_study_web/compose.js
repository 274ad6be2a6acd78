// How each presentation mode puts a stereo pair on the screen, pixel for pixel: one image pixel
// per device pixel, no scaling, nothing interpolated (docs/readers.md#presentation-modes).
// left and right are gray levels (Uint8Array, width * height, row by row).
"use strict";

const MODES = {
  "sbs": "side by side, full width (left image on the left: parallel viewing, 3D monitors)",
  "sbs-crossed": "side by side, crossed (right image on the left: cross-eyed free viewing)",
  "sbs-half": "side by side, half width (3D TVs in SBS mode: every other column)",
  "tb": "top-bottom, full height (left image on top)",
  "tb-half": "top-bottom, half height (3D TVs in TB mode: every other row)",
  "rows": "row-interleaved (passive polarized monitors: even rows left)",
  "columns": "column-interleaved (autostereoscopic monitors: even columns left)",
  "anaglyph": "anaglyph red-cyan (red: left eye)",
  "2d": "2D: one eye's image only (a plain monitor)",
};

// The size of the screen area a mode needs for w x h images.
function composedSize(mode, w, h) {
  if (mode === "sbs" || mode === "sbs-crossed") return [2 * w, h];
  if (mode === "tb") return [w, 2 * h];
  return [w, h];
}

// The composed RGBA pixels. swap exchanges the eyes (a display whose first row or column goes
// to the right eye).
function compose(mode, left, right, w, h, swap) {
  if (swap) [left, right] = [right, left];
  const [W, H] = composedSize(mode, w, h);
  const out = new Uint8ClampedArray(W * H * 4);
  const put = (x, y, r, g, b) => {
    const i = 4 * (x + W * y);
    out[i] = r; out[i + 1] = g; out[i + 2] = b; out[i + 3] = 255;
  };
  const hw = Math.floor(w / 2), hh = Math.floor(h / 2);
  for (let y = 0; y < H; ++y) {
    for (let x = 0; x < W; ++x) {
      let v = 0;
      switch (mode) {
        case "sbs": v = x < w ? left[x + w * y] : right[x - w + w * y]; break;
        case "sbs-crossed": v = x < w ? right[x + w * y] : left[x - w + w * y]; break;
        case "sbs-half":
          v = x < hw ? left[2 * x + w * y] : x < 2 * hw ? right[2 * (x - hw) + w * y] : 0;
          break;
        case "tb": v = y < h ? left[x + w * y] : right[x + w * (y - h)]; break;
        case "tb-half":
          v = y < hh ? left[x + w * 2 * y] : y < 2 * hh ? right[x + w * 2 * (y - hh)] : 0;
          break;
        case "rows": v = (y % 2 === 0 ? left : right)[x + w * y]; break;
        case "columns": v = (x % 2 === 0 ? left : right)[x + w * y]; break;
        case "anaglyph": {
          const g = right[x + w * y];
          put(x, y, left[x + w * y], g, g);
          continue;
        }
        default: v = left[x + w * y];  // 2d
      }
      put(x, y, v, v, v);
    }
  }
  return {width: W, height: H, rgba: out};
}

// The location cue: a ring two pixels wide, two pixels outside the ROI, at gray level 255.
function drawCue(gray, w, h, box) {
  const x0 = box.x0 - 4, y0 = box.y0 - 4, x1 = box.x0 + box.size + 3, y1 = box.y0 + box.size + 3;
  for (let y = Math.max(0, y0); y <= Math.min(h - 1, y1); ++y) {
    for (let x = Math.max(0, x0); x <= Math.min(w - 1, x1); ++x) {
      const inner = x >= x0 + 2 && x <= x1 - 2 && y >= y0 + 2 && y <= y1 - 2;
      if (!inner) gray[x + w * y] = 255;
    }
  }
}
