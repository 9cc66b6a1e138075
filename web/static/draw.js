// The world drawn as SVG from the server's scene: each body's corners in metres (y up),
// its point mass, the storage area left of storage_x. One view for all of a trial's
// drawings, so the tower stays put from step to step.
"use strict";

function sceneView(scenes) {
  let x0 = Infinity, x1 = -Infinity, y1 = 0;
  for (const scene of scenes) {
    if (!scene) continue;
    x0 = Math.min(x0, scene.storage_x); x1 = Math.max(x1, scene.storage_x);
    for (const body of scene.bodies) for (const [x, y] of body.corners) {
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
    }
  }
  const pad = 0.06 * Math.max(x1 - x0, y1, 0.1);
  return { x: x0 - pad, y: -y1 - pad, w: x1 - x0 + 2 * pad, h: y1 + 2 * pad };
}

function bodyColour(body) {
  for (const value of Object.values(body.labels || {})) {
    if (/^[a-z]+$/i.test(value) && CSS.supports("color", value)) return value;
  }
  return body.fixed ? "#5a5a5a" : "#d6a864";
}

function drawScene(scene, view, { labels = true, highlight = null } = {}) {
  const svg = svgEl("svg", { viewBox: `${view.x} ${view.y} ${view.w} ${view.h}`, role: "img",
                             "aria-label": "the world" });
  if (!scene) return svg;
  svg.append(svgEl("rect", { x: view.x, y: view.y, width: scene.storage_x - view.x, height: view.h,
                             fill: "#eeeeee" }));
  svg.append(svgEl("line", { x1: view.x, x2: view.x + view.w, y1: 0, y2: 0, stroke: "#000",
                             "stroke-width": view.h / 150 }));
  for (const body of scene.bodies) {
    const points = body.corners.map(([x, y]) => `${x},${-y}`).join(" ");
    const asked = body.name === highlight;
    svg.append(svgEl("polygon", { points, fill: bodyColour(body),
                                  stroke: asked ? "#2458b3" : body.held ? "#5b6475" : "#000",
                                  "stroke-width": view.h / (asked ? 40 : 120), "data-body": body.name }));
    if (body.point) {
      svg.append(svgEl("circle", { cx: body.point[0], cy: -body.point[1], r: view.h / 40, fill: "#aa1414" }));
    }
  }
  // Names last, over every body, so that no body hides another's name.
  for (const body of labels ? scene.bodies : []) {
    const cx = body.corners.reduce((s, c) => s + c[0], 0) / body.corners.length;
    const top = Math.max(...body.corners.map((c) => c[1]));
    const text = svgEl("text", { x: cx, y: -top + view.h / 22, "font-size": view.h / 20,
                                 "text-anchor": "middle", fill: body.fixed ? "#fff" : "#000" });
    text.textContent = body.name;
    svg.append(text);
  }
  return svg;
}
