// Pose panel: with "Rig" on, the model comes skinned with its walk (?animation=walk),
// and the panel shows a slider per joint that bends the three.js SkinnedMesh in the
// page, with no request to the server, and a button that plays the walk. A joint bends
// about the axis across its bone and the forward direction (+z), the axis the walk
// swings the limbs about; its rest pose is the bind pose, so every slider at 0 shows
// the model as built.

import * as THREE from 'three';

const FORWARD = new THREE.Vector3( 0, 0, 1 );
const RANGE = 90; // degrees either way

/** The axis (unit, in the bone's frame) joint `bone` bends about. */
export function bendAxis( bone ) {

	const here = bone.getWorldPosition( new THREE.Vector3() );
	const children = bone.children.filter( ( child ) => child.isBone );
	const along = new THREE.Vector3();
	if ( children.length ) {

		for ( const child of children ) along.add( child.getWorldPosition( new THREE.Vector3() ) );
		along.divideScalar( children.length ).sub( here );

	} else if ( bone.parent?.isBone ) along.copy( here ).sub( bone.parent.getWorldPosition( new THREE.Vector3() ) );
	const axis = along.cross( FORWARD );
	return axis.lengthSq() > 1e-12 ? axis.normalize() : new THREE.Vector3( 1, 0, 0 );

}

export class PosePanel {

	/**
	 * @param {(selector: string) => HTMLElement} $
	 * @param {import('./viewer.js').Viewer} viewer
	 * @param {(rigged: boolean) => void} onRig called when "Rig" is switched
	 */
	constructor( $, viewer, onRig ) {

		this.viewer = viewer;
		this.toggle = $( '#pose-rig' );
		this.play = $( '#pose-play' );
		this.list = $( '#pose-joints' );
		this.joints = new Map(); // name -> {bone, axis, rest, input}
		this.mixer = null;
		this.action = null;
		this.frame = null;
		this.last = 0; // ms timestamp of the last walk frame
		this.toggle.addEventListener( 'change', () => onRig( this.toggle.checked ) );
		this.play.addEventListener( 'click', () => this.setPlaying( ! this.playing ) );
		this.clear();

	}

	get rigged() {

		return this.toggle.checked;

	}

	get playing() {

		return this.frame !== null;

	}

	/** Show the joints of the loaded glTF `gltf` (its bones), or nothing if it has none. */
	show( gltf ) {

		this.clear();
		const bones = [];
		gltf.scene.traverse( ( node ) => node.isBone && node.parent?.isBone && bones.push( node ) );
		gltf.scene.updateMatrixWorld( true );
		for ( const bone of bones ) {

			const name = bone.userData.name ?? bone.name;
			const input = Object.assign( document.createElement( 'input' ), {
				type: 'range', min: -RANGE, max: RANGE, step: 1, value: 0,
			} );
			input.dataset.joint = name;
			input.setAttribute( 'aria-label', `Bend ${name}` );
			const label = document.createElement( 'label' );
			label.append( name, input );
			this.list.append( label );
			this.joints.set( name, { bone, axis: bendAxis( bone ), rest: bone.quaternion.clone(), input } );
			input.addEventListener( 'input', () => this.bend( name, Number( input.value ) ) );

		}
		const walk = gltf.animations.find( ( clip ) => clip.name === 'walk' );
		if ( walk ) {

			this.mixer = new THREE.AnimationMixer( gltf.scene );
			this.action = this.mixer.clipAction( walk );

		}
		this.play.disabled = ! walk;

	}

	/** Bend joint `name` by `degrees` from its rest pose, and draw. */
	bend( name, degrees ) {

		const joint = this.joints.get( name );
		if ( ! joint ) return;
		joint.input.value = String( degrees );
		const turn = new THREE.Quaternion().setFromAxisAngle( joint.axis, THREE.MathUtils.degToRad( degrees ) );
		joint.bone.quaternion.copy( joint.rest ).multiply( turn );
		this.viewer.render();

	}

	/** Run (or pause) the walk: a frame loop that only lives while it plays. */
	setPlaying( on ) {

		if ( ! this.action || on === this.playing ) return;
		this.play.textContent = on ? 'Pause walk' : 'Play walk';
		if ( ! on ) {

			cancelAnimationFrame( this.frame );
			this.frame = null;
			this.action.paused = true;
			return;

		}
		this.action.paused = false;
		this.action.play();
		this.last = performance.now();
		const step = ( now ) => {

			this.mixer.update( Math.max( 0, now - this.last ) / 1000 );
			this.last = now;
			this.viewer.render();
			this.frame = requestAnimationFrame( step );

		};
		this.frame = requestAnimationFrame( step );

	}

	/** Forget the shown joints and stop the walk (a new model, or "Rig" off). */
	clear() {

		this.setPlaying( false );
		this.mixer?.stopAllAction();
		this.mixer = null;
		this.action = null;
		this.joints.clear();
		this.list.replaceChildren();
		this.play.disabled = true;
		this.play.textContent = 'Play walk';

	}

}
