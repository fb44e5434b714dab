// The first-person view: what the vehicle's forward camera sees (simulator/config/simulator.yaml
// depth_sensor: 90° horizontal field of view, centre 0.10 m ahead of base_link, gimbal-level:
// it follows the vehicle's yaw only), drawn with three.js in the map frame (x forward at start,
// y left, z up; REP 103).
import {
  BoxGeometry, Color, CylinderGeometry, DirectionalLight, Fog, GridHelper, HemisphereLight,
  InstancedMesh, Line, LineBasicMaterial, BufferGeometry, Float32BufferAttribute, MathUtils,
  Matrix4, Mesh, MeshLambertMaterial, PerspectiveCamera, PlaneGeometry, Quaternion, Scene,
  Vector3, WebGLRenderer,
} from "three";

const CYLINDER = 3;     // visualization_msgs/Marker types and actions
const ACTION_ADD = 0;
const ACTION_DELETEALL = 3;

export class FirstPersonView {
  // camera: {horizontal_fov_deg, offset_m: [x, y, z], follow_body_tilt}; goalXm: the goal line.
  constructor(canvas, camera, goalXm) {
    this.canvas = canvas;
    this.cameraConfig = camera;
    this.renderer = new WebGLRenderer({ canvas, antialias: false, powerPreference: "low-power" });
    this.renderer.setPixelRatio(1);
    this.scene = new Scene();
    this.scene.background = new Color(0xbfd8ee);
    this.scene.fog = new Fog(0xbfd8ee, 15, 70);
    this.camera = new PerspectiveCamera(60, 4 / 3, 0.05, 200);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new HemisphereLight(0xe8f0ff, 0x4a5a30, 1.6));
    const sun = new DirectionalLight(0xffffff, 1.4);
    sun.position.set(-20, 30, 50);
    this.scene.add(sun);

    // Ground (z = 0) with a 1 m grid: the motion cue between the trunks.
    const ground = new Mesh(new PlaneGeometry(240, 120), new MeshLambertMaterial({ color: 0x6d8a4a }));
    ground.position.set(35, 0, 0);
    this.scene.add(ground);
    const grid = new GridHelper(120, 120, 0x4d6632, 0x5b7a3c);
    grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the ground is x-y
    grid.position.set(35, 0, 0.01);
    this.scene.add(grid);

    // The goal line across the forest's far end, and a post at each side.
    const goal = new MeshLambertMaterial({ color: 0xd03030 });
    const line = new Mesh(new BoxGeometry(0.3, 20, 0.04), goal);
    line.position.set(goalXm, 0, 0.02);
    this.scene.add(line);
    for (const y of [-10, 10]) {
      const post = new Mesh(new BoxGeometry(0.2, 0.2, 3), goal);
      post.position.set(goalXm, y, 1.5);
      this.scene.add(post);
    }

    this.trunkMaterial = new MeshLambertMaterial({ color: 0x735230 });
    this.trunkGeometry = new CylinderGeometry(1, 1, 1, 14).rotateX(Math.PI / 2);  // axis along z
    this.trunks = null;
    this.path = new Line(new BufferGeometry(), new LineBasicMaterial({ color: 0xffb000 }));
    this.scene.add(this.path);
    this.pose = { x: 1.5, y: 0, z: 1, q: { x: 0, y: 0, z: 0, w: 1 } };
    this.resize();
  }

  // visualization_msgs/MarkerArray of the forest: every ADD cylinder is a trunk (pose = its
  // centre, scale = diameter, diameter, height). Returns the trunks as {x, y, radius, height}.
  setForest(markerArray) {
    let trees = [];
    for (const m of markerArray.markers) {
      if (m.action === ACTION_DELETEALL) trees = [];
      if (m.action !== ACTION_ADD || m.type !== CYLINDER) continue;
      trees.push({ x: m.pose.position.x, y: m.pose.position.y, z: m.pose.position.z,
                   radius: m.scale.x / 2, height: m.scale.z });
    }
    if (this.trunks) {
      this.scene.remove(this.trunks);
      this.trunks.dispose();
    }
    this.trunks = new InstancedMesh(this.trunkGeometry, this.trunkMaterial, Math.max(1, trees.length));
    this.trunks.count = trees.length;
    const mat = new Matrix4();
    const q = new Quaternion();
    trees.forEach((t, i) => {
      mat.compose(new Vector3(t.x, t.y, t.z), q, new Vector3(t.radius, t.radius, t.height));
      this.trunks.setMatrixAt(i, mat);
    });
    this.trunks.instanceMatrix.needsUpdate = true;
    this.scene.add(this.trunks);
    return trees;
  }

  // nav_msgs/Path in map: the planned trajectory, drawn as a line.
  setPath(points) {
    const xyz = [];
    for (const p of points) xyz.push(p.x, p.y, p.z);
    this.path.geometry.dispose();
    this.path.geometry = new BufferGeometry();
    this.path.geometry.setAttribute("position", new Float32BufferAttribute(xyz, 3));
  }

  // The vehicle's pose in map (base_link): position and orientation quaternion.
  setPose(position, orientation) {
    this.pose = { x: position.x, y: position.y, z: position.z, q: orientation };
  }

  resize() {
    const w = Math.max(1, this.canvas.clientWidth);
    const h = Math.max(1, this.canvas.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    // three's fov is vertical: the one that gives the sensor's horizontal field of view.
    const hfov = MathUtils.degToRad(this.cameraConfig.horizontal_fov_deg);
    this.camera.fov = MathUtils.radToDeg(2 * Math.atan(Math.tan(hfov / 2) / this.camera.aspect));
    this.camera.updateProjectionMatrix();
  }

  render() {
    if (this.canvas.width !== this.canvas.clientWidth || this.canvas.height !== this.canvas.clientHeight) {
      this.resize();
    }
    const { x, y, z, q } = this.pose;
    const body = new Quaternion(q.x, q.y, q.z, q.w);
    if (!this.cameraConfig.follow_body_tilt) {
      // Gimbal-level: the vehicle's yaw only.
      const yaw = Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
      body.setFromAxisAngle(new Vector3(0, 0, 1), yaw);
    }
    const [ox, oy, oz] = this.cameraConfig.offset_m;
    const eye = new Vector3(ox, oy, oz).applyQuaternion(body).add(new Vector3(x, y, z));
    const forward = new Vector3(1, 0, 0).applyQuaternion(body);
    this.camera.up.copy(new Vector3(0, 0, 1).applyQuaternion(body));
    this.camera.position.copy(eye);
    this.camera.lookAt(eye.clone().add(forward));
    this.renderer.render(this.scene, this.camera);
  }
}
