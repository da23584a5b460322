// robojac's control panel: sliders, readouts, overlay toggles and an IK target beside the
// meshcat scene. Talks JSON to the viewer's control channel (/control); the scene itself
// arrives on meshcat's own websocket (/). See robojac/viewer/control.py for the messages.
"use strict";

(function () {
  const config = window.ROBOJAC || {};
  const params = new URLSearchParams(location.search);
  const withToken = (url) =>
    config.token ? url + (url.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(config.token) : url;
  const wsBase = (location.protocol === "https:" ? "wss://" : "ws://") + location.host;
  const THREE = MeshCat.THREE;

  const scenePage = params.get("panel") === "0"; // the scene alone: no panel, no handle
  if (scenePage) document.body.classList.add("no-panel");

  // the scene: meshcat's viewer, global as in meshcat's own page (tests read viewer.scene)
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  holdFramesDuringBursts(viewer);
  viewer.connect(withToken(wsBase + "/"));

  const panel = document.getElementById("robojac-panel");
  const rj = {
    page: 0, // this page's id, from the init message
    seq: 0, // the last request this page sent
    acked: 0, // the newest of them the server has answered
    init: null,
    state: null,
    q: [], // the pose shown by this page's sliders (user coordinates)
    sliders: {}, // dof or follower name -> {range, number, row}
    readouts: {},
    overlays: {},
    ik: {},
    ikDirty: false, // the target fields were edited since the last state
    socket: null,
    handle: null,
    states: 0, // state messages received (tests and the latency script count them)
  };
  window.robojac = rj;

  // A pose arrives as one scene command per link, a millisecond or two apart. A frame drawn in
  // the middle shows half a pose, and where a frame is slow to draw (software WebGL) the rest
  // waits for it: hold the frame while commands keep coming, for at most HOLD_MAX ms.
  function holdFramesDuringBursts(v) {
    const QUIET = 8; // [ms] without a command: the burst is over
    const HOLD_MAX = 50; // [ms] the longest a frame is held
    let last = -Infinity;
    let first = null;
    const handle = v.handle_command_message.bind(v);
    v.handle_command_message = (message) => {
      last = performance.now();
      if (first === null) first = last;
      handle(message);
    };
    const render = v.render.bind(v);
    v.render = () => {
      const now = performance.now();
      if (first !== null && now - last < QUIET && now - first < HOLD_MAX) return; // next frame
      first = null;
      render();
    };
  }

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "text") e.textContent = v;
      else if (k === "class") e.className = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) if (c) e.appendChild(c);
    return e;
  }

  function send(message) {
    if (!rj.socket || rj.socket.readyState !== WebSocket.OPEN) return false;
    rj.seq += 1;
    message.seq = rj.seq;
    rj.socket.send(JSON.stringify(message));
    return true;
  }

  // ---------------------------------------------------------------------------------------
  // the panel, built from the init message

  function build(init) {
    rj.init = init;
    // indices into the state's q (a closed chain's passive joints have one too)
    const indices = init.joints.filter((j) => j.index !== undefined).map((j) => j.index);
    rj.q = new Array(indices.length ? Math.max(...indices) + 1 : 0).fill(0);
    panel.textContent = "";
    panel.appendChild(el("h1", { text: `${init.robot} · ${init.frame}` }));

    panel.appendChild(el("h2", { text: "joints" }));
    for (const j of init.joints) {
      // a mimic follower moves with its leader, a closed chain's passive joint with the loops
      const follower = j.leader !== undefined || j.passive === true;
      const range = el("input", {
        type: "range", min: j.min, max: j.max, step: "any", "data-joint": j.name,
        "aria-label": j.name,
      });
      const number = el("input", {
        type: "number", step: j.angle ? "0.01" : "0.001", "data-joint-value": j.name,
        "aria-label": `${j.name} value`,
      });
      const title = j.passive ? `${j.name} (passive)` : follower ? `${j.name} (mimics ${j.leader})` : j.name;
      const label = el("label", { text: title, title: title });
      if (follower) {
        range.disabled = true;
        number.disabled = true;
        if (j.passive) range.setAttribute("data-passive", "");
        else range.setAttribute("data-mimics", j.leader);
      } else {
        range.addEventListener("input", () => moved(j, Number(range.value)));
        number.addEventListener("change", () => {
          const v = Number(number.value);
          if (Number.isFinite(v)) moved(j, v);
        });
      }
      const row = el("div", { class: "rj-joint" + (follower ? " rj-follower" : "") }, label, range, number);
      panel.appendChild(row);
      rj.sliders[j.name] = { range, number, joint: j };
    }

    panel.appendChild(el("h2", { text: "analysis (robojac singularity)" }));
    const dl = el("dl", { class: "rj-readouts" });
    const labels = {
      rank: "rank", singular: "singular", manipulability: "manipulability",
      sigma_min: "sigma_min", condition_number: "condition number", lost: "lost directions",
      position: "position", rpy: "rpy",
    };
    for (const name of init.readouts) {
      const dd = el("dd", { "data-readout": name, text: "…" });
      dl.appendChild(el("dt", { text: labels[name] || name }));
      dl.appendChild(dd);
      rj.readouts[name] = dd;
    }
    panel.appendChild(dl);

    panel.appendChild(el("h2", { text: "overlays" }));
    const toggles = el("div", { class: "rj-overlays" });
    for (const name of init.overlays) {
      const box = el("input", { type: "checkbox", "data-overlay": name });
      box.addEventListener("change", () => send({ type: "overlay", name, visible: box.checked }));
      toggles.appendChild(el("label", {}, box, document.createTextNode(" " + name)));
      rj.overlays[name] = box;
    }
    panel.appendChild(toggles);
    rj.toggles = toggles;

    panel.appendChild(el("h2", { text: "IK target (drag the sphere, or type)" }));
    const grid = el("div", { class: "rj-ik" });
    const units = { x: "m", y: "m", z: "m", roll: "rad", pitch: "rad", yaw: "rad" };
    for (const name of init.ik_fields) {
      const input = el("input", { type: "number", step: "0.01", "data-ik": name });
      input.addEventListener("input", () => { rj.ikDirty = true; });
      input.addEventListener("keydown", (ev) => { if (ev.key === "Enter") solve("solve"); });
      grid.appendChild(el("label", { text: `${name} [${units[name]}]` }, input));
      rj.ik[name] = input;
    }
    panel.appendChild(grid);
    const solveButton = el("button", { type: "button", "data-ik": "solve", text: "solve" });
    solveButton.addEventListener("click", () => solve("solve"));
    const status = el("span", { class: "rj-status", "data-ik": "status", text: "" });
    rj.ik.status = status;
    panel.appendChild(el("div", { class: "rj-row" }, solveButton, status));

    panel.appendChild(el("h2", { text: "pose" }));
    const copy = el("button", { type: "button", "data-action": "copy", text: "copy q" });
    const reset = el("button", { type: "button", "data-action": "reset", text: "reset" });
    const qtext = el("input", { class: "rj-qtext", readonly: "", "data-q-text": "", "aria-label": "q" });
    copy.addEventListener("click", () => {
      qtext.select();
      if (navigator.clipboard && window.isSecureContext) {
        navigator.clipboard.writeText(qtext.value).catch(() => document.execCommand("copy"));
      } else {
        document.execCommand("copy");
      }
      copy.textContent = "copied";
      setTimeout(() => { copy.textContent = "copy q"; }, 1200);
    });
    reset.addEventListener("click", () => send({ type: "reset" }));
    panel.appendChild(el("div", { class: "rj-row" }, copy, reset));
    panel.appendChild(qtext);
    rj.qtext = qtext;
    rj.error = el("div", { class: "rj-error", "data-error": "" });
    panel.appendChild(rj.error);

    makeHandle(init.size);
  }

  function moved(joint, value) {
    const v = Math.min(Math.max(value, -1e9), 1e9);
    rj.q[joint.index] = v;
    const s = rj.sliders[joint.name];
    s.range.value = v;
    if (document.activeElement !== s.number) s.number.value = format(v);
    followLeaders();
    const q = {};
    rj.init.joints.forEach((j) => {
      if (j.leader === undefined && !j.passive) q[j.name] = rj.q[j.index];
    });
    send({ type: "pose", q });
  }

  function followLeaders() {
    for (const j of rj.init.joints) {
      if (j.leader === undefined) continue;
      const lead = rj.sliders[j.leader].joint;
      const v = j.multiplier * rj.q[lead.index] + j.offset;
      rj.sliders[j.name].range.value = v;
      rj.sliders[j.name].number.value = format(v);
    }
  }

  function format(v) {
    return Number(v).toPrecision(6).replace(/(\.\d*?)0+$/, "$1").replace(/\.$/, "");
  }

  function solve(mode, target) {
    const t = target || {};
    if (!target) {
      for (const name of rj.init.ik_fields) t[name] = Number(rj.ik[name].value);
    }
    for (const name of rj.init.ik_fields) {
      if (!Number.isFinite(t[name])) {
        rj.ik.status.textContent = `not solved: ${name} is not a number`;
        rj.ik.status.className = "rj-status rj-bad";
        return;
      }
    }
    rj.ikDirty = false;
    if (mode === "solve") {
      rj.ik.status.textContent = "solving…";
      rj.ik.status.className = "rj-status";
    }
    send({ type: "ik", target: t, mode });
  }

  // ---------------------------------------------------------------------------------------
  // state from the server

  function apply(state) {
    rj.state = state;
    rj.states += 1;
    rj.appliedAt = performance.timeOrigin + performance.now(); // [ms] epoch, across pages
    if (state.page === rj.page) rj.acked = Math.max(rj.acked, state.seq);
    const mine = rj.seq > rj.acked; // this page has asked for a newer pose: keep its sliders
    if (!mine) {
      rj.q = state.q.slice();
      for (const j of rj.init.joints) {
        const s = rj.sliders[j.name];
        const v = j.leader === undefined ? state.q[j.index] : state.followers[j.name];
        s.range.value = v;
        if (document.activeElement !== s.number) s.number.value = format(v);
      }
    }
    for (const [name, dd] of Object.entries(rj.readouts)) {
      dd.textContent = state.readouts[name];
    }
    rj.readouts.singular.className = state.values.singular ? "rj-singular" : "";
    if (state.reach && !rj.overlays.reach) buildReach(state.reach);
    for (const [name, box] of Object.entries(rj.overlays)) {
      box.checked = name === "reach" ? !!(state.reach && state.reach.visible) : !!state.overlays[name];
    }
    const fields = rj.init.ik_fields;
    const editing = fields.some((n) => document.activeElement === rj.ik[n]);
    if (!rj.ikDirty && !editing) {
      fields.forEach((n, i) => { rj.ik[n].value = format(state.target[i]); });
    }
    const status = state.ik_status;
    rj.ik.status.textContent = status || "the target follows the tool";
    rj.ik.status.className =
      "rj-status" + (status === "solved" ? " rj-good" : status ? " rj-bad" : "");
    rj.qtext.value = state.q_text;
    rj.error.textContent = state.status
      ? state.status
      : state.clipped.length ? `clipped to the limits: ${state.clipped.join(", ")}` : "";
    if (!dragging) placeHandle(state.target);
  }

  // the reachability map (serve --reach): a toggle and the colour scale of D
  function buildReach(reach) {
    const box = el("input", { type: "checkbox", "data-overlay": "reach" });
    box.addEventListener("change", () => send({ type: "overlay", name: "reach", visible: box.checked }));
    rj.toggles.appendChild(el("label", {}, box, document.createTextNode(" reach")));
    rj.overlays.reach = box;
    const stops = reach.legend.map((t) => `${t.color} ${t.index}%`).join(", ");
    const bar = el("div", { class: "rj-reach-bar" });
    bar.style.background = `linear-gradient(to right, ${stops})`;
    const ticks = el("div", { class: "rj-reach-ticks" });
    for (const t of reach.legend) ticks.appendChild(el("span", { text: String(t.index) }));
    const legend = el(
      "div", { class: "rj-reach", "data-reach-legend": "" },
      el("div", { text: `reachability index D [%] of ${reach.frame} (viridis): ` +
        `${reach.shown} of ${reach.voxels} voxels reach a pose, ${reach.resolution} m` }),
      bar, ticks
    );
    rj.toggles.after(legend);
  }

  function connect() {
    const socket = new WebSocket(withToken(wsBase + "/control"));
    rj.socket = socket;
    socket.onmessage = (ev) => {
      const message = JSON.parse(ev.data);
      if (message.type === "init") {
        rj.page = message.page;
        build(message);
      } else if (message.type === "state") {
        if (rj.init) apply(message);
      } else if (message.type === "error") {
        rj.acked = rj.seq; // refused: nothing newer of this page is waiting
        if (rj.error) rj.error.textContent = message.message;
      }
    };
    socket.onclose = () => {
      if (rj.error) rj.error.textContent = "disconnected from the robojac server";
    };
  }

  // ---------------------------------------------------------------------------------------
  // the IK handle: a sphere with the target's axes, dragged on the plane facing the camera

  let dragging = false;
  const raycaster = new THREE.Raycaster();
  const plane = new THREE.Plane();

  function robotNode() {
    // the robot's world: meshcat's /meshcat/robojac node (the scene is shifted to centre it)
    return viewer.scene_tree.find(["meshcat", "robojac"]).object;
  }

  function makeHandle(size) {
    const r = 0.05 * size;
    const group = new THREE.Group();
    group.name = "robojac-ik-handle";
    const sphere = new THREE.Mesh(
      new THREE.SphereGeometry(r, 24, 16),
      new THREE.MeshBasicMaterial({ color: 0xff8c1a, transparent: true, opacity: 0.85 })
    );
    group.add(sphere);
    const colors = [0xe63946, 0x2dc653, 0x1d4ed8];
    const axes = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
    axes.forEach((a, k) => group.add(new THREE.ArrowHelper(a, new THREE.Vector3(), 3.5 * r, colors[k], r, 0.6 * r)));
    // drawn over the robot (the target is often inside the tool): always visible, grabbable
    group.traverse((o) => {
      if (o.material) { o.material.depthTest = false; o.material.transparent = true; }
      o.renderOrder = 10;
    });
    rj.handle = group;
    robotNode().add(group);
    viewer.set_dirty();
  }

  function placeHandle(target) {
    if (!rj.handle) return;
    const node = robotNode();
    if (rj.handle.parent !== node) node.add(rj.handle); // the node was recreated
    rj.handle.position.set(target[0], target[1], target[2]);
    rj.handle.rotation.set(target[3], target[4], target[5], "ZYX"); // R = Rz Ry Rx (URDF rpy)
    rj.handle.updateMatrixWorld(true);
    viewer.set_dirty();
  }

  function pointerRay(ev) {
    const rect = viewer.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(
      ((ev.clientX - rect.left) / rect.width) * 2 - 1,
      -((ev.clientY - rect.top) / rect.height) * 2 + 1
    );
    raycaster.setFromCamera(ndc, viewer.camera);
  }

  const pane = document.getElementById("meshcat-pane");
  pane.addEventListener("pointerdown", (ev) => {
    if (!rj.handle || ev.button !== 0) return;
    pointerRay(ev);
    const hits = raycaster.intersectObject(rj.handle.children[0], false);
    if (!hits.length) return;
    dragging = true;
    if (viewer.controls) viewer.controls.enabled = false;
    ev.stopPropagation(); // the orbit controls do not see it
    ev.preventDefault();
    const normal = new THREE.Vector3();
    viewer.camera.getWorldDirection(normal);
    const centre = new THREE.Vector3();
    rj.handle.getWorldPosition(centre);
    plane.setFromNormalAndCoplanarPoint(normal, centre);
  }, true);

  function dragTo(ev, mode) {
    pointerRay(ev);
    const world = new THREE.Vector3();
    if (!raycaster.ray.intersectPlane(plane, world)) return;
    const local = robotNode().worldToLocal(world.clone());
    rj.handle.position.copy(local);
    rj.handle.updateMatrixWorld(true);
    viewer.set_dirty();
    const f = rj.init.ik_fields;
    const target = { x: local.x, y: local.y, z: local.z };
    for (const name of f.slice(3)) target[name] = Number(rj.ik[name].value) || 0;
    f.slice(0, 3).forEach((n) => { rj.ik[n].value = format(target[n]); });
    solve(mode, target);
  }

  window.addEventListener("pointermove", (ev) => {
    if (dragging) { ev.preventDefault(); dragTo(ev, "drag"); }
  }, true);
  window.addEventListener("pointerup", (ev) => {
    if (!dragging) return;
    dragTo(ev, "solve");
    dragging = false;
    if (viewer.controls) viewer.controls.enabled = true;
  }, true);
  pane.addEventListener("mousedown", (ev) => { if (dragging) ev.stopPropagation(); }, true);

  if (!scenePage) connect();
})();
