// The 3D viewer of aeroscan's demo report. Bundled with three.js into one
// classic script (report_viewer.js) so the report opens from file:// with no
// network and no ES-module loading.
//
// Input: window.AEROSCAN_VIEWER_DATA, set by viewer_data.js (written by
// apps/demo_report.cc):
//   scene: {positions: [x,y,z,...] (ENU metres), indices: [a,b,c,...],
//           colors: [r,g,b,...] linear 0..1 or null}
//   strategies: [{name, color: "#rrggbb", path: [x,y,z,...],
//                 frustums: [x,y,z,...] (pairs of points: line segments),
//                 errors: {positions, colors (sRGB 0..1)} or null: the
//                 reconstruction's points coloured by their error,
//                 model: true when window.AEROSCAN_VIEWER_MODELS[name] holds
//                 its textured model (glTF binary, base64; Y up)}]
// Output: draws into #viewer; #viewer-surfaces chooses the surface shown
// (the true scene, a strategy's textured model or its error colours) and
// #viewer-toggles the tours. It reports what it drew on #viewer-status so a
// headless browser can check it: data-state = "rendered" | "error",
// data-drawn-pixels = pixels that differ from the background; once the
// models are parsed, data-surfaces = "name:pixels;..." with each surface
// drawn alone, and data-models = "loaded" | "failed: why". The page's
// #surface=NAME (e.g. index.html#surface=optimized%20model) opens on that
// surface once the models are in.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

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

// A reconstruction's points coloured by error (sRGB colours, as evaluate
// writes them), a few pixels each whatever the distance.
function ErrorPoints(errors) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.Float32BufferAttribute(errors.positions, 3));
  const linear = errors.colors.map((c) => Math.pow(c, 2.2));
  geometry.setAttribute('color', new THREE.Float32BufferAttribute(linear, 3));
  return new THREE.Points(geometry, new THREE.PointsMaterial({ size: 3, sizeAttenuation: false, vertexColors: true }));
}

function Base64Bytes(text) {
  const raw = atob(text);
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; ++i) bytes[i] = raw.charCodeAt(i);
  return bytes.buffer;
}

// A textured model from its glTF binary, turned from glTF's Y up to the
// report's Z up and drawn unlit: the photos already hold the light.
function ParseModel(base64) {
  return new GLTFLoader().parseAsync(Base64Bytes(base64), '').then((gltf) => {
    const root = gltf.scene;
    root.rotation.x = Math.PI / 2;
    root.traverse((node) => {
      if (!node.isMesh) return;
      const old = node.material;
      node.material = new THREE.MeshBasicMaterial({ map: old.map || null, side: THREE.DoubleSide });
      old.dispose();
    });
    return root;
  });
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

  // The surfaces to choose from: the true scene first; models join once parsed.
  const surfaces = [{ name: 'true scene', object: mesh }];
  const surfaceHost = document.getElementById('viewer-surfaces');
  function ShowSurface(chosen) {
    for (const s of surfaces) s.object.visible = s === chosen;
    Draw();
  }
  function AddSurfaceChoice(surface) {
    if (!surfaceHost) return;
    const label = document.createElement('label');
    const radio = document.createElement('input');
    radio.type = 'radio';
    radio.name = 'viewer-surface';
    radio.checked = surface === surfaces[0];
    radio.addEventListener('change', () => { if (radio.checked) ShowSurface(surface); });
    label.append(radio, ' ' + surface.name);
    surfaceHost.append(' ', label);
    surface.radio = radio;
  }
  AddSurfaceChoice(surfaces[0]);

  const toggles = document.getElementById('viewer-toggles');
  const tourGroups = [];
  for (const s of data.strategies || []) {
    const group = new THREE.Group();
    if (s.path && s.path.length >= 6) group.add(Polyline(s.path, s.color));
    if (s.frustums && s.frustums.length >= 6) group.add(Segments(s.frustums, s.color));
    scene.add(group);
    tourGroups.push(group);
    if (s.errors && s.errors.positions.length >= 3) {
      const points = ErrorPoints(s.errors);
      points.visible = false;
      scene.add(points);
      surfaces.push({ name: s.name + ' errors', object: points });
      AddSurfaceChoice(surfaces[surfaces.length - 1]);
    }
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

  // Each surface drawn alone (no tours), as pixels off the background.
  function MeasureSurfaces() {
    const tours = tourGroups.map((g) => g.visible);
    tourGroups.forEach((g) => { g.visible = false; });
    const counts = surfaces.map((s) => {
      ShowSurface(s);
      return s.name + ':' + CountDrawnPixels(ReadFrame(renderer), background);
    });
    tourGroups.forEach((g, i) => { g.visible = tours[i]; });
    // index.html#surface=NAME opens on that surface (a link to a model).
    const asked = decodeURIComponent((window.location.hash.match(/surface=([^&]*)/) || [])[1] || '');
    const shown = surfaces.find((s) => s.name === asked) || surfaces[0];
    if (shown.radio) shown.radio.checked = true;
    ShowSurface(shown);
    if (status) status.dataset.surfaces = counts.join(';');
  }

  // The textured models, parsed from their scripts after the first frame.
  const models = window.AEROSCAN_VIEWER_MODELS || {};
  const wanted = (data.strategies || []).filter((s) => s.model);
  Promise.all(wanted.map((s) => {
    if (!models[s.name]) return Promise.reject(new Error('no model script for ' + s.name));
    return ParseModel(models[s.name]).then((root) => ({ s, root }));
  })).then((loaded) => {
    for (const { s, root } of loaded) {
      root.visible = false;
      scene.add(root);
      surfaces.push({ name: s.name + ' model', object: root });
      AddSurfaceChoice(surfaces[surfaces.length - 1]);
    }
    MeasureSurfaces();
    if (status) status.dataset.models = 'loaded';
  }, (e) => {
    MeasureSurfaces();
    if (status) status.dataset.models = 'failed: ' + (e && e.message ? e.message : String(e));
  });
}

try {
  Start();
} catch (e) {
  SetStatus('error', '3D viewer failed: ' + (e && e.message ? e.message : String(e)));
  throw e;
}
