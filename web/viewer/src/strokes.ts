// Line art in world coordinates drawn onto a 2-D canvas: each stroke is one colour's segments as
// one path, so a view of thousands of glyphs is a handful of canvas calls.

// Segments x0, y0, x1, y1 (world units), one colour and width (CSS pixels).
export interface Stroke { segments: ArrayLike<number>; colour: string; width: number; }

// The world point at the canvas's centre, canvas pixels per world unit, the canvas's size.
export interface WorldToPixels { x: number; y: number; scale: number; width: number; height: number; }

// A colour of three floats 0..1 as CSS.
export const css = (c: number[]) => `rgb(${c.map((v) => Math.round(v * 255)).join(',')})`;

// Clears the rectangle `clip` (x, y, width, height in canvas pixels) to `background` and draws
// `strokes` within it in order (later ones on top).
export function strokeAll(g: CanvasRenderingContext2D, strokes: Stroke[], v: WorldToPixels,
                          background: string, pixelRatio: number, clip: number[]) {
  const [cx0, cy0, cw, ch] = clip, cx1 = cx0 + cw, cy1 = cy0 + ch;
  g.save();
  g.beginPath();
  g.rect(cx0, cy0, cw, ch);
  g.clip();
  g.fillStyle = background;
  g.fillRect(cx0, cy0, cw, ch);
  const ox = v.width / 2 - v.x * v.scale, oy = v.height / 2 + v.y * v.scale, s = v.scale;
  g.lineCap = 'butt';
  for (const stroke of strokes) {
    const p = stroke.segments;
    if (p.length === 0) continue;
    g.beginPath();
    for (let i = 0; i < p.length; i += 4) {
      const x0 = ox + p[i] * s, y0 = oy - p[i + 1] * s, x1 = ox + p[i + 2] * s, y1 = oy - p[i + 3] * s;
      // Segments wholly outside the clip are left out of the path (zoomed in, most are).
      if ((x0 < cx0 && x1 < cx0) || (x0 > cx1 && x1 > cx1) || (y0 < cy0 && y1 < cy0) || (y0 > cy1 && y1 > cy1)) continue;
      g.moveTo(x0, y0);
      g.lineTo(x1, y1);
    }
    g.strokeStyle = stroke.colour;
    g.lineWidth = stroke.width * pixelRatio;
    g.stroke();
  }
  g.restore();
}
