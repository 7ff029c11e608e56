// Entering VR: the walk viewer's scene seen through a headset (WebXR `immersive-vr`), with
// three.js's XR manager doing the per-eye projections and poses from the headset's views.
//
// The walk camera hangs under a rig; in VR the rig puts the headset's starting pose where the
// walk camera stood, looking where it looked, so a person leans and steps from there. Every
// frame the head's position is held to the core's clearance rule (the floor plan's `allowed`):
// a step through a wall moves the rig back instead, and the floor plan follows the head.

import * as THREE from './vendor/three/three.module.js';

/** The rig's matrix for a walk pose: the headset's local space (x right, y up, −z ahead at the
 * start) placed at `t` (the panorama's frame: X right, Y forward, Z up) turned by `yaw`. */
export function rigMatrix(t, yaw) {
  const m = new THREE.Matrix4().makeRotationY(-yaw);
  m.setPosition(t[0], t[2], -t[1]);
  return m;
}

/** A three.js world point as a position in the panorama's camera frame. */
export const toPanorama = (v) => [v.x, -v.z, v.y];

/** Whether this browser offers immersive VR (false without WebXR or without a headset). */
export async function vrSupported() {
  if (!navigator.xr) return false;
  try {
    return await navigator.xr.isSessionSupported('immersive-vr');
  } catch {
    return false;
  }
}

export class VrSession {
  constructor(walk) {
    this.walk = walk;
    this.session = null;
    this.good = null;
  }

  async start() {
    const { walk } = this;
    const session = await navigator.xr.requestSession('immersive-vr', { optionalFeatures: ['local-floor'] });
    const renderer = walk.renderer;
    renderer.xr.enabled = true;
    renderer.xr.setReferenceSpaceType('local');
    walk.rig.matrix.copy(rigMatrix(walk.plan.t, walk.yaw));
    walk.rig.matrixWorldNeedsUpdate = true;
    walk.camera.position.set(0, 0, 0);
    walk.camera.rotation.set(0, 0, 0);
    walk.xr = true;
    await renderer.xr.setSession(session);
    this.session = session;
    this.good = walk.plan.t.slice();
    session.addEventListener('end', () => this.ended());
    renderer.setAnimationLoop(() => this.frame());
  }

  frame() {
    const { walk } = this;
    const renderer = walk.renderer;
    const head = renderer.xr.getCamera();
    const at = toPanorama(new THREE.Vector3().setFromMatrixPosition(head.matrixWorld));
    if (walk.plan.allowed(at)) {
      this.good = at;
      walk.plan.move(at, false);
    } else if (this.good) {
      // Through a wall: move the rig back by the step the head took beyond the allowed place.
      const back = new THREE.Vector3(this.good[0] - at[0], this.good[2] - at[2], -(this.good[1] - at[1]));
      walk.rig.matrix.premultiply(new THREE.Matrix4().makeTranslation(back.x, back.y, back.z));
      walk.rig.matrixWorldNeedsUpdate = true;
    }
    walk.sky.position.setFromMatrixPosition(head.matrixWorld);
    walk.learned.visible = false;
    renderer.render(walk.scene, walk.camera);
  }

  ended() {
    const { walk } = this;
    walk.renderer.setAnimationLoop(null);
    walk.renderer.xr.enabled = false;
    walk.xr = false;
    walk.rig.matrix.identity();
    walk.rig.matrixWorldNeedsUpdate = true;
    walk.plan.move(walk.plan.t, true);
    walk.draw();
  }
}
