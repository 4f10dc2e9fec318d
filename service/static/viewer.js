// Viewer: owns the three.js scene, camera, renderer and orbit controls. It shows one
// model at a time (setContent / clear), frames the camera from the model's bounds,
// draws a ground grid, toggles wireframe and flat shading, highlights a selected part
// and picks parts under the pointer. It renders on demand only (no animation loop,
// no damping), so a screenshot taken after `render()` is deterministic; `snapshot`
// renders a larger PNG with a transparent background.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

// Directions from the model's centre to the camera. The model faces +z, y is up and
// +x is the model's left, so "side" looks at its left flank.
const VIEWS = {
	front: new THREE.Vector3( 0, 0.15, 1 ),
	side: new THREE.Vector3( 1, 0.15, 0 ),
	threeQuarter: new THREE.Vector3( 0.75, 0.45, 1 ),
};

const HIGHLIGHT = new THREE.Color( 0x2f7dff );
// One colour for every part (the hash #mono, or setMonochrome): at odd √2 levels the
// parts' borders zig-zag, which part colours would show as shape.
const MONOCHROME = new THREE.Color( 0xb4bac6 );
const CLICK_SLOP_PX = 4;

/** Free the geometries, materials and textures of the meshes under `object`. */
export function disposeObject( object ) {

	object.traverse( ( node ) => {

		if ( ! node.isMesh ) return;
		node.geometry.dispose();
		const materials = Array.isArray( node.material ) ? node.material : [ node.material ];
		for ( const material of materials ) {

			for ( const value of Object.values( material ) ) {

				if ( value?.isTexture ) value.dispose();

			}
			material.dispose();

		}

	} );

}

export class Viewer {

	/**
	 * @param {HTMLElement} container element the canvas fills
	 * @param {{onPick?: (object: THREE.Object3D|null) => void, preserveDrawingBuffer?: boolean}} options
	 *   onPick is called with the part clicked in the view (null for empty space);
	 *   preserveDrawingBuffer keeps the last frame readable from the canvas (for tests)
	 */
	constructor( container, { onPick = () => {}, preserveDrawingBuffer = false } = {} ) {

		this.container = container;
		this.onPick = onPick;
		this.content = null;
		this.selected = null;
		this.wireframe = false;
		this.flatShading = false;
		this.monochrome = location.hash.slice( 1 ).split( '&' ).includes( 'mono' );
		this.view = 'threeQuarter';

		this.scene = new THREE.Scene();
		this.scene.background = new THREE.Color( 0xeef0f3 );
		this.scene.add( new THREE.HemisphereLight( 0xffffff, 0x8a8f99, 2.0 ) );
		const key = new THREE.DirectionalLight( 0xffffff, 2.2 );
		key.position.set( 3, 6, 4 );
		const fill = new THREE.DirectionalLight( 0xffffff, 0.8 );
		fill.position.set( -4, 2, -3 );
		this.scene.add( key, fill );

		this.camera = new THREE.PerspectiveCamera( 40, 1, 0.01, 1000 );

		// alpha: the canvas can be transparent where nothing is drawn (snapshots); the
		// view itself always draws its background colour
		this.renderer = new THREE.WebGLRenderer( { antialias: true, alpha: true, preserveDrawingBuffer } );
		this.renderer.setPixelRatio( Math.min( window.devicePixelRatio, 2 ) );
		container.appendChild( this.renderer.domElement );

		this.controls = new OrbitControls( this.camera, this.renderer.domElement );
		this.controls.enableDamping = false;
		this.controls.addEventListener( 'change', () => this.render() );

		this.grid = null;
		this.raycaster = new THREE.Raycaster();
		this.loader = new GLTFLoader();

		this._listenForClicks();
		new ResizeObserver( () => this.resize() ).observe( container );
		this.resize();

	}

	/** Parse GLB bytes into a glTF result ({scene, asset, ...}); does not show it. */
	parse( arrayBuffer ) {

		return this.loader.parseAsync( arrayBuffer, '' );

	}

	/**
	 * Show `object` in place of the current model, disposing the old one.
	 * Each mesh gets its own material so highlighting one part leaves the others alone.
	 * @param {THREE.Object3D} object
	 * @param {{frame?: boolean}} options frame: move the camera to fit the model
	 */
	setContent( object, { frame = true } = {} ) {

		this.clear();
		const originals = new Set();
		object.traverse( ( node ) => {

			if ( ! node.isMesh ) return;
			originals.add( node.material );
			node.material = node.material.clone();
			node.material.userData.emissive = node.material.emissive?.clone();
			node.material.userData.color = node.material.color?.clone();

		} );
		originals.forEach( ( material ) => material.dispose() );

		this.content = object;
		this.scene.add( object );
		this._applyMaterialModes();
		this._updateGrid();
		if ( frame ) this.setView( this.view );
		else this.render();

	}

	/** Remove the current model and free its GPU resources. */
	clear() {

		if ( ! this.content ) return;
		this.scene.remove( this.content );
		disposeObject( this.content );
		this.content = null;
		this.selected = null;

	}

	/** The model's world-space bounding box (empty if there is none). */
	bounds() {

		return this.content ? new THREE.Box3().setFromObject( this.content ) : new THREE.Box3();

	}

	/**
	 * Frame the model from a named direction: "front", "side" or "threeQuarter".
	 * The distance fits the bounding sphere inside both the vertical and horizontal fov.
	 */
	setView( name ) {

		this.view = name;
		const box = this.bounds();
		if ( box.isEmpty() ) {

			this.render();
			return;

		}
		const sphere = box.getBoundingSphere( new THREE.Sphere() );
		const radius = Math.max( sphere.radius, 1e-3 );
		const vfov = THREE.MathUtils.degToRad( this.camera.fov );
		const hfov = 2 * Math.atan( Math.tan( vfov / 2 ) * this.camera.aspect );
		const distance = 1.1 * radius / Math.sin( Math.min( vfov, hfov ) / 2 );

		const direction = VIEWS[ name ].clone().normalize();
		this.camera.position.copy( sphere.center ).addScaledVector( direction, distance );
		this.camera.near = distance / 100;
		this.camera.far = distance * 100;
		this.camera.updateProjectionMatrix();
		this.controls.target.copy( sphere.center );
		this.controls.maxDistance = distance * 20;
		this.controls.update();
		this.render();

	}

	setWireframe( on ) {

		this.wireframe = on;
		this._applyMaterialModes();
		this.render();

	}

	setFlatShading( on ) {

		this.flatShading = on;
		this._applyMaterialModes();
		this.render();

	}

	setMonochrome( on ) {

		this.monochrome = on;
		this._applyMaterialModes();
		this.render();

	}

	/**
	 * Highlight `object` (a part node) and, more faintly, the parts below it.
	 * @param {THREE.Object3D|null} object
	 */
	select( object ) {

		this.selected = object;
		this.content?.traverse( ( node ) => {

			const material = node.material;
			if ( ! node.isMesh || ! material.emissive ) return;
			material.emissive.copy( material.userData.emissive );
			material.emissiveIntensity = 1;

		} );
		object?.traverse( ( node ) => {

			const material = node.material;
			if ( ! node.isMesh || ! material.emissive ) return;
			material.emissive.copy( HIGHLIGHT );
			material.emissiveIntensity = node === object ? 0.9 : 0.35;

		} );
		this.render();

	}

	/** The mesh under client coordinates (x, y), or null. */
	pick( clientX, clientY ) {

		if ( ! this.content ) return null;
		const rect = this.renderer.domElement.getBoundingClientRect();
		const ndc = new THREE.Vector2(
			( ( clientX - rect.left ) / rect.width ) * 2 - 1,
			- ( ( clientY - rect.top ) / rect.height ) * 2 + 1,
		);
		this.raycaster.setFromCamera( ndc, this.camera );
		const hit = this.raycaster.intersectObject( this.content, true ).find( ( h ) => h.object.isMesh );
		return hit ? hit.object : null;

	}

	/** Counts over the shown meshes: {meshes, triangles, vertices}. */
	sceneStats() {

		const stats = { meshes: 0, triangles: 0, vertices: 0 };
		this.content?.traverse( ( node ) => {

			if ( ! node.isMesh ) return;
			const geometry = node.geometry;
			const corners = geometry.index ? geometry.index.count : geometry.attributes.position.count;
			stats.meshes += 1;
			stats.triangles += corners / 3;
			stats.vertices += geometry.attributes.position.count;

		} );
		return stats;

	}

	resize() {

		const { clientWidth: width, clientHeight: height } = this.container;
		if ( width === 0 || height === 0 ) return;
		this.camera.aspect = width / height;
		this.camera.updateProjectionMatrix();
		this.renderer.setSize( width, height );
		this.render();

	}

	render() {

		this.renderer.render( this.scene, this.camera );

	}

	/**
	 * The current view as a PNG `scale` times the canvas's pixel size, with a
	 * transparent background and no ground grid. The drawing buffer is enlarged, drawn
	 * and encoded (toBlob reads the canvas at once) and restored in the same task, so
	 * nothing shows on screen and preserveDrawingBuffer is not needed.
	 * @returns {Promise<Blob>}
	 */
	snapshot( scale = 2 ) {

		const { renderer, scene } = this;
		const ratio = renderer.getPixelRatio();
		const background = scene.background;
		const grid = this.grid?.visible;
		let blob;
		try {

			scene.background = null;
			if ( this.grid ) this.grid.visible = false;
			renderer.setClearColor( 0x000000, 0 );
			renderer.setPixelRatio( ratio * scale ); // the buffer only: the CSS size stays
			this.render();
			blob = new Promise( ( resolve, reject ) => renderer.domElement.toBlob(
				( png ) => ( png ? resolve( png ) : reject( new Error( 'the view could not be encoded' ) ) ), 'image/png' ) );

		} finally {

			scene.background = background;
			if ( this.grid ) this.grid.visible = grid;
			renderer.setPixelRatio( ratio );
			this.render();

		}
		return blob;

	}

	_applyMaterialModes() {

		this.content?.traverse( ( node ) => {

			if ( ! node.isMesh ) return;
			node.material.wireframe = this.wireframe;
			const own = node.material.userData.color;
			if ( own ) node.material.color.copy( this.monochrome ? MONOCHROME : own );
			if ( node.material.flatShading !== this.flatShading ) {

				node.material.flatShading = this.flatShading;
				node.material.needsUpdate = true;

			}

		} );

	}

	// A ground grid at y = 0 whose cell is a power of ten near a tenth of the model size.
	_updateGrid() {

		const size = this.bounds().getSize( new THREE.Vector3() );
		const extent = Math.max( size.x, size.z, size.y, 1e-3 );
		const cell = 10 ** Math.round( Math.log10( extent / 10 ) );
		const divisions = 2 * Math.ceil( ( 1.5 * extent ) / cell );
		if ( this.grid?.userData.cell === cell && this.grid.userData.divisions === divisions ) return;
		if ( this.grid ) {

			this.scene.remove( this.grid );
			this.grid.geometry.dispose();
			this.grid.material.dispose();

		}
		this.grid = new THREE.GridHelper( cell * divisions, divisions, 0x9aa1ad, 0xc9cdd4 );
		this.grid.userData = { cell, divisions };
		this.scene.add( this.grid );

	}

	// A click (press and release without dragging) picks; a drag orbits.
	_listenForClicks() {

		const canvas = this.renderer.domElement;
		let down = null;
		canvas.addEventListener( 'pointerdown', ( e ) => {

			down = { x: e.clientX, y: e.clientY, button: e.button };

		} );
		canvas.addEventListener( 'pointerup', ( e ) => {

			if ( ! down || down.button !== 0 ) return;
			const moved = Math.hypot( e.clientX - down.x, e.clientY - down.y );
			down = null;
			if ( moved <= CLICK_SLOP_PX ) this.onPick( this.pick( e.clientX, e.clientY ) );

		} );

	}

}
