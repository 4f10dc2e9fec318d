// App wiring: loads the recipes from the service (client.js), builds the parameter panel
// (gui.js), sends parameters through a RequestQueue (queue.js) and shows the returned GLB
// (viewer.js, parts.js), keeps the URL in step with the state, shows stats and errors,
// and exposes `window.procmod` for browser tests. The hash #preserve-drawing-buffer (the
// browser tests set it) keeps the canvas readable after a frame, for screenshots.

import {
	HttpError, Reconnect, ServerBusy, ServerLost, fetchModel, fieldErrors, getModelSource, getRecipe, getRecipes, modelStats, modelUrl,
	postModel,
} from './client.js';
import { ParamPanel, parseFieldValue, schemaFields } from './gui.js';
import { PartTree, partName } from './parts.js';
import { RequestQueue } from './queue.js';
import { Viewer, disposeObject } from './viewer.js';

const DEBOUNCE_MS = 150;
const DOWNLOAD_FORMATS = [ 'glb', 'obj', 'stl', 'usdz' ];
const PRESERVE_DRAWING_BUFFER = location.hash === '#preserve-drawing-buffer';

const $ = ( selector ) => document.querySelector( selector );

// ---------------------------------------------------------------------------------
// State

const state = {
	recipes: [], // from GET /api/recipes
	recipe: null, // name of the chosen recipe
	version: null, // its version
	fields: [], // its parameter fields, from the schema
	params: {}, // current control values
	linkNotes: [], // problems with the opened link, shown until the user edits
	shown: null, // {recipe, params, key} of the model in the view
	selectedPart: null, // name of the selected part
};

const stats = {
	faces: null, vertices: null, // from the server's headers
	triangles: 0, meshes: 0, sceneVertices: 0, // counted in the three.js scene
	buildMs: null, encodeMs: null, cache: null, etag: null, key: null,
};

let frameNext = true; // frame the camera on the first model of a recipe
let settle = null;
let ready = null;

function setStatus( status ) {

	document.body.dataset.status = status;
	if ( status === 'loading' ) {

		if ( ! settle ) ready = new Promise( ( resolve ) => ( settle = resolve ) );

	} else if ( settle ) {

		settle( status );
		settle = null;

	}

}

const queue = new RequestQueue( {
	run: generate,
	// A retry sends the current parameters, never this job's (they may be older).
	onError: ( error, job ) => failed( error, 'model', () => queue.isCurrent( job ) && send() ),
	isFinal: ( error ) => error instanceof HttpError,
	onBusy: () => setStatus( 'loading' ),
	onIdle: ( outcome ) => setStatus( outcome ),
	delayMs: DEBOUNCE_MS,
} );
const reconnect = new Reconnect( () => hideBanner( 'lost' ) );

// ---------------------------------------------------------------------------------
// Views

const viewer = new Viewer( $( '#view' ), {
	onPick: ( mesh ) => selectPart( tree.partOf( mesh ) ),
	preserveDrawingBuffer: PRESERVE_DRAWING_BUFFER,
} );
const tree = new PartTree( $( '#parts' ), ( part ) => selectPart( part ) );
const panel = new ParamPanel( $( '#panel' ), ( params, final ) => paramsChanged( params, final ) );

function selectPart( part ) {

	state.selectedPart = part ? partName( part ) : null;
	viewer.select( part );
	tree.select( part );
	const info = $( '#selection' );
	if ( part ) {

		const faces = part.userData.faces;
		info.textContent = `${state.selectedPart}${faces !== undefined ? ` · ${faces.toLocaleString( 'en' )} faces` : ''}`;

	} else info.textContent = '';
	info.hidden = ! part;

}

function showStats() {

	const n = ( value ) => ( value === null ? '–' : value.toLocaleString( 'en' ) );
	const build = stats.buildMs === null ? ( stats.cache === 'hit' ? 'cached' : '–' ) : `${stats.buildMs.toFixed( 1 )} ms`;
	$( '#stats' ).textContent = `${n( stats.faces )} faces · ${n( stats.vertices )} vertices · `
		+ `${n( stats.triangles )} triangles · build ${build} · cache ${stats.cache ?? '–'}`;

}

/** Banner kind: "lost" (server gone, probing), "busy" (build still running) or "error". */
function showBanner( kind, message ) {

	const banner = $( '#banner' );
	banner.className = kind;
	banner.querySelector( '.message' ).textContent = message;
	banner.hidden = false;

}

function hideBanner( kind ) {

	if ( ! kind || $( '#banner' ).className === kind ) $( '#banner' ).hidden = true;

}

// ---------------------------------------------------------------------------------
// URL state: ?recipe=<name>&<param>=<value>..., or ?key=<content key> (a model's
// Content-Location stem), which opens that recipe with the key's parameters.

function writeUrl() {

	const query = new URLSearchParams( { recipe: state.recipe } );
	for ( const field of state.fields ) query.set( field.name, String( state.params[ field.name ] ) );
	history.replaceState( null, '', `${location.pathname}?${query}${location.hash}` );

}

/** Parameters named in `query` that parse for their field; the rest keep defaults. */
function paramsFromQuery( defaults, query ) {

	const params = { ...defaults };
	const unreadable = [];
	for ( const field of state.fields ) {

		if ( ! query.has( field.name ) ) continue;
		const value = parseFieldValue( field, query.get( field.name ) );
		if ( value === undefined ) unreadable.push( `${field.name}=${query.get( field.name )}` );
		else params[ field.name ] = value;

	}
	return { params, unreadable };

}

// ---------------------------------------------------------------------------------
// Loading recipes and models

async function start() {

	setStatus( 'loading' );
	try {

		state.recipes = await getRecipes();

	} catch ( error ) {

		setStatus( failed( error, 'start', start ) );
		return;

	}
	const picker = $( '#recipe' );
	picker.replaceChildren( ...state.recipes.map( ( recipe ) => {

		const option = new Option( recipe.title ?? recipe.name, recipe.name );
		option.title = recipe.description ?? '';
		return option;

	} ) );
	let query = new URLSearchParams( location.search );
	const notes = [];
	if ( query.has( 'key' ) ) {

		const linked = await linkedSource( query.get( 'key' ), notes );
		if ( linked === undefined ) return;
		if ( linked ) query = linked;

	}
	const wanted = query.get( 'recipe' );
	const known = state.recipes.some( ( recipe ) => recipe.name === wanted );
	if ( wanted && ! known ) notes.push( `The link names an unknown recipe "${wanted}".` );
	await loadRecipe( known ? wanted : state.recipes[ 0 ]?.name, { query: known ? query : null, notes } );

}

/**
 * The recipe and parameters behind a linked content key, as a query (?recipe=...&...);
 * null, with a note, for a key the server does not know; undefined when it failed.
 */
async function linkedSource( key, notes ) {

	try {

		const source = await getModelSource( key );
		const values = Object.entries( source.params ).map( ( [ name, value ] ) => [ name, String( value ) ] );
		return new URLSearchParams( [ [ 'recipe', source.recipe ], ...values ] );

	} catch ( error ) {

		if ( error instanceof HttpError && error.status === 404 ) {

			notes.push( `The server does not know the linked model ${key} (it may have restarted).` );
			return null;

		}
		setStatus( failed( error, 'start', start ) );
		return undefined;

	}

}

/** Open recipe `name`, its controls at the values in `query` (a link's), else the defaults. */
async function loadRecipe( name, { query = null, notes = [] } = {} ) {

	if ( ! name ) return;
	setStatus( 'loading' );
	let recipe;
	try {

		recipe = await getRecipe( name );

	} catch ( error ) {

		setStatus( failed( error, 'recipe', () => loadRecipe( name, { query, notes } ) ) );
		return;

	}
	queue.reset();
	frameNext = true;
	state.recipe = recipe.name;
	state.version = recipe.version;
	state.selectedPart = null;
	$( '#recipe' ).value = recipe.name;
	$( '#recipe-description' ).textContent = recipe.description ?? '';
	state.fields = schemaFields( recipe.schema );
	const defaults = Object.fromEntries( state.fields.map( ( field ) => [ field.name, field.default ] ) );
	const { params, unreadable } = query ? paramsFromQuery( defaults, query ) : { params: defaults, unreadable: [] };
	state.params = params;
	state.linkNotes = unreadable.length ? [ ...notes, `Ignored unreadable values in the link: ${unreadable.join( ', ' )}` ] : notes;
	panel.build( recipe.title ?? recipe.name, state.fields, params );
	panel.showErrors( new Map(), state.linkNotes );
	send();

}

/**
 * Queue a request for `params`. A final change goes at once; provisional ones (a
 * slider being dragged) are coalesced: the newest is sent DEBOUNCE_MS after the first
 * of a burst, so a long drag still updates the model as it goes.
 */
function paramsChanged( params, final ) {

	state.params = params;
	state.linkNotes = [];
	if ( final ) send();
	else queue.later( nextJob );

}

/** The job for the current state, as it is sent (the URL follows what was sent). */
function nextJob() {

	writeUrl();
	const body = JSON.stringify( state.params );
	return { id: `${state.recipe}\n${body}`, recipe: state.recipe, body };

}

const send = () => queue.send( nextJob() );

async function generate( job ) {

	const response = await postModel( job.recipe, job.body, 'glb', 'model/gltf-binary' );
	const bytes = await response.arrayBuffer();
	let gltf;
	try {

		gltf = await viewer.parse( bytes );

	} catch ( error ) {

		throw new Error( `could not read the model the server sent: ${error.message}` );

	}
	if ( ! queue.isCurrent( job ) ) {

		disposeObject( gltf.scene ); // the recipe changed while this was out
		return queue.outcome;

	}

	Object.assign( stats, modelStats( response.headers ) );
	viewer.setContent( gltf.scene, { frame: frameNext } );
	document.body.classList.add( 'has-model' );
	frameNext = false;
	const { triangles, meshes, vertices: sceneVertices } = viewer.sceneStats();
	Object.assign( stats, { triangles, meshes, sceneVertices } );
	const associations = gltf.parser.associations;
	tree.show( gltf.scene, ( object ) => associations.get( object )?.nodes !== undefined );
	selectPart( state.selectedPart ? tree.find( state.selectedPart ) : null );

	state.shown = { recipe: job.recipe, params: JSON.parse( job.body ), key: stats.key, asset: gltf.asset };
	panel.showErrors( new Map(), state.linkNotes );
	hideBanner( 'error' );
	hideBanner( 'busy' );
	showStats();
	updateDownloads();
	return 'ready';

}

/**
 * Report a failed request and return the status to show. A lost server shows the
 * banner and, once it answers again, runs `retry` (the newest one of each `kind`);
 * a busy one runs it after its Retry-After; a 422 is shown at the controls.
 */
function failed( error, kind, retry ) {

	if ( error instanceof ServerBusy ) {

		showBanner( 'busy', `The model is taking a while to build; trying again in ${error.retryAfter} s…` );
		if ( retry ) setTimeout( retry, error.retryAfter * 1000 );

	} else if ( error instanceof ServerLost ) {

		showBanner( 'lost', `Lost contact with the procmod server (${error.message}). Retrying…` );
		reconnect.retry( kind, retry );

	} else if ( error instanceof HttpError && error.status === 422 ) {

		showValidation( error.detail );

	} else {

		showBanner( 'error', error instanceof HttpError ? `Server error ${error.status}: ${error.message}` : error.message );
		console.error( error );

	}
	return 'error';

}

/** Put 422 messages next to the controls their `loc` names; the rest at the panel's top. */
function showValidation( detail ) {

	const { byField, general } = fieldErrors( detail, new Set( state.fields.map( ( field ) => field.name ) ) );
	panel.showErrors( byField, [ ...state.linkNotes, ...general ] );

}

// ---------------------------------------------------------------------------------
// Downloads: GET /api/models/<key>.<ext>, or a POST with ?format if the key is gone.

function updateDownloads() {

	for ( const format of DOWNLOAD_FORMATS ) {

		const link = $( `#download-${format}` );
		link.href = modelUrl( state.shown.key, format );
		link.download = `${state.shown.recipe}-${String( state.shown.key ).slice( 0, 12 )}.${format}`;
		link.removeAttribute( 'aria-disabled' );

	}

}

async function download( format, link ) {

	try {

		const response = await fetchModel( state.shown, format );
		const url = URL.createObjectURL( await response.blob() );
		const save = Object.assign( document.createElement( 'a' ), { href: url, download: link.download } );
		save.click();
		setTimeout( () => URL.revokeObjectURL( url ), 60_000 );

	} catch ( error ) {

		failed( error, 'download', null );

	}

}

// ---------------------------------------------------------------------------------
// Controls outside the panel

$( '#recipe' ).addEventListener( 'change', ( event ) => loadRecipe( event.target.value ) );
for ( const button of document.querySelectorAll( '[data-view]' ) ) {

	button.addEventListener( 'click', () => viewer.setView( button.dataset.view ) );

}
$( '#wireframe' ).addEventListener( 'change', ( event ) => viewer.setWireframe( event.target.checked ) );
$( '#flat' ).addEventListener( 'change', ( event ) => viewer.setFlatShading( event.target.checked ) );
$( '#banner .close' ).addEventListener( 'click', () => hideBanner( 'error' ) );
for ( const format of DOWNLOAD_FORMATS ) {

	const link = $( `#download-${format}` );
	link.addEventListener( 'click', ( event ) => {

		event.preventDefault();
		if ( state.shown ) download( format, link );

	} );

}

// ---------------------------------------------------------------------------------
// Test hook

window.procmod = {
	state,
	stats,
	viewer,
	panel,
	tree,
	/** Resolves with "ready" or "error" once no request is out or pending. */
	get ready() {

		return ready;

	},
	/** Select a part by name (null clears), as a click in the part tree would. */
	selectPart: ( name ) => selectPart( name === null ? null : tree.find( name ) ),
};

start();
