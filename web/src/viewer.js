// The 3D viewer of aeroscan's demo report. Bundled with three.js into one
// classic script (report_viewer.js) so the report opens from file:// with no
// network and no ES-module loading.
//
// Input: window.AEROSCAN_VIEWER_DATA, set by viewer_data.js (written by
// apps/demo_report.cc):
//   scene: {positions: [x,y,z,...] (ENU metres), indices: [a,b,c,...],
//           colors: [r,g,b,...] linear 0..1 or null}
//   strategies: [{name, color: "#rrggbb", path: [x,y,z,...],
//                 frustums: [x,y,z,...] (pairs of points: line segments)}]
// Output: draws into #viewer, and reports what it drew on #viewer-status
// (data-state = "rendered" | "error", data-drawn-pixels = pixels that differ
// from the background) so a headless browser can check it.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const kBackground = 0xf4f6f8;

function SetStatus(state, text, drawn) {
  const status = document.getElementById('viewer-status');
  if (!status) return;
  status.dataset.state = state;
  if (drawn !== undefined) status.dataset.drawnPixels = String(drawn);
  status.textContent = text;
}

function SceneMesh(scene) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(scene.positions, 3));
  geometry.setIndex(scene.indices);
  const material = new THREE.MeshLambertMaterial({ color: 0xffffff, side: THREE.DoubleSide });
  if (scene.colors && scene.colors.length === scene.positions.length) {
    geometry.setAttribute('color', new THREE.Float32BufferAttribute(scene.colors, 3));
    material.vertexColors = true;
  } else {
    material.color = new THREE.Color(0xb8b8b8);
  }
  geometry.computeVertexNormals();
  return new THREE.Mesh(geometry, material);
}

function Polyline(points, color) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  return new THREE.Line(geometry, new THREE.LineBasicMaterial({ color }));
}

function Segments(points, color) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
  return new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color }));
}

// The drawn frame's pixels as RGBA bytes (the drawing buffer is preserved).
function ReadFrame(renderer) {
  const gl = renderer.getContext();
  const pixels = new Uint8Array(gl.drawingBufferWidth * gl.drawingBufferHeight * 4);
  gl.readPixels(0, 0, gl.drawingBufferWidth, gl.drawingBufferHeight, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  return pixels;
}

// Pixels of `frame` that differ from the background colour `bg` (RGBA bytes).
function CountDrawnPixels(frame, bg) {
  let drawn = 0;
  for (let i = 0; i < frame.length; i += 4) {
    if (Math.abs(frame[i] - bg[0]) + Math.abs(frame[i + 1] - bg[1]) + Math.abs(frame[i + 2] - bg[2]) > 12) {
      ++drawn;
    }
  }
  return drawn;
}

function Start() {
  const data = window.AEROSCAN_VIEWER_DATA;
  const host = document.getElementById('viewer');
  if (!host) return;
  if (!data || !data.scene) {
    SetStatus('error', '3D viewer: no viewer data (viewer_data.js missing or empty)');
    return;
  }
  const width = host.clientWidth || 960, height = host.clientHeight || 600;
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    SetStatus('error', '3D viewer unavailable: this browser gives no WebGL (' + e.message + ')');
    return;
  }
  renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
  renderer.setSize(width, height);
  renderer.setClearColor(kBackground, 1);
  host.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  const mesh = SceneMesh(data.scene);
  scene.add(mesh);
  scene.add(new THREE.HemisphereLight(0xdfe8ff, 0x6b6250, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(0.5, -0.6, 1.0);
  scene.add(sun);

  const toggles = document.getElementById('viewer-toggles');
  for (const s of data.strategies || []) {
    const group = new THREE.Group();
    if (s.path && s.path.length >= 6) group.add(Polyline(s.path, s.color));
    if (s.frustums && s.frustums.length >= 6) group.add(Segments(s.frustums, s.color));
    scene.add(group);
    if (toggles) {
      const label = document.createElement('label');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = true;
      box.addEventListener('change', () => {
        group.visible = box.checked;
        Draw();
      });
      const swatch = document.createElement('span');
      swatch.className = 'swatch';
      swatch.style.background = s.color;
      label.append(box, swatch, ' ' + s.name);
      toggles.appendChild(label);
    }
  }

  // Frame everything from the south-west, looking down at about 35 degrees.
  const box = new THREE.Box3().setFromObject(scene);
  const center = box.getCenter(new THREE.Vector3());
  const radius = Math.max(1, box.getSize(new THREE.Vector3()).length() / 2);
  const camera = new THREE.PerspectiveCamera(45, width / height, radius / 200, radius * 20);
  camera.up.set(0, 0, 1);
  const distance = radius / Math.sin(THREE.MathUtils.degToRad(45 / 2)) * 0.75;
  const dir = new THREE.Vector3(-0.58, -0.58, 0.57).normalize();
  camera.position.copy(center).addScaledVector(dir, distance);
  camera.lookAt(center);

  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(center);
  controls.update();
  controls.saveState();
  const reset = document.getElementById('viewer-reset');
  if (reset) reset.addEventListener('click', () => { controls.reset(); Draw(); });

  function Draw() {
    renderer.render(scene, camera);
  }
  controls.addEventListener('change', Draw);
  window.addEventListener('resize', () => {
    const w = host.clientWidth || width, h = host.clientHeight || height;
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    renderer.setSize(w, h);
    Draw();
  });

  // The background as this browser draws it (colour management may shift
  // it from kBackground), then the frame: the count says whether it drew.
  const shown = scene.children.map((child) => child.visible);
  scene.children.forEach((child) => { child.visible = false; });
  Draw();
  const background = ReadFrame(renderer).slice(0, 4);
  scene.children.forEach((child, i) => { child.visible = shown[i]; });
  Draw();
  const frame = ReadFrame(renderer);
  const drawn = CountDrawnPixels(frame, background);
  const total = frame.length / 4;
  const triangles = data.scene.indices.length / 3;
  const rect = renderer.domElement.getBoundingClientRect();
  const status = document.getElementById('viewer-status');
  if (status) {
    status.dataset.rect = [rect.left + window.scrollX, rect.top + window.scrollY, rect.width, rect.height]
        .map(Math.round).join(',');
  }
  SetStatus(drawn > 0 ? 'rendered' : 'blank',
            '3D viewer: ' + triangles + ' triangles, ' + (data.strategies || []).length +
            ' tours; drew ' + drawn + ' of ' + total + ' pixels. Drag to orbit, scroll to zoom.',
            drawn);
}

try {
  Start();
} catch (e) {
  SetStatus('error', '3D viewer failed: ' + (e && e.message ? e.message : String(e)));
  throw e;
}
