// App wiring: loads recipes and presets (client.js), builds the panel (gui.js, tools.js),
// sends parameters through a RequestQueue (queue.js), shows the returned GLB (viewer.js,
// parts.js), keeps the URL and page history in step (history.js: undo, redo), draws
// variations (vary.js), shows stats and measures (stats.js), errors (banner.js) and
// downloads (downloads.js), poses a rigged model (pose.js: sliders per joint and the
// walk, all in the page), and exposes `window.procmod` for browser tests. The hash
// #preserve-drawing-buffer (the tests set it) keeps the canvas readable after a frame.

import {
	HttpError, Reconnect, ServerBusy, ServerLost, fieldErrors, getPresets, getRecipe, getRecipes, linkedQuery, modelStats, postModel,
} from './client.js';
import { hideBanner, showBanner } from './banner.js';
import { Downloads } from './downloads.js';
import { ParamPanel, schemaFields } from './gui.js';
import { PageHistory, paramsFromQuery, queryOf } from './history.js';
import { PartTree, partName } from './parts.js';
import { PosePanel } from './pose.js';
import { RequestQueue } from './queue.js';
import { measuresOf, statsText } from './stats.js';
import { mulberry32, parseSeed, varyParams } from './vary.js';
import { Viewer, disposeObject } from './viewer.js';

const DEBOUNCE_MS = 150;
const VARY_ATTEMPTS = 8; // draws of one seed tried before giving up on the recipe's rules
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
	seed: null, // of the variation in the controls, kept in the URL (null: none)
	writeMode: null, // "replace": the next URL write replaces the entry (no undo step)
	lastError: null, // of the last failed request
};

const stats = {
	faces: null, vertices: null, // from the server's headers
	triangles: 0, meshes: 0, sceneVertices: 0, // counted in the three.js scene
	buildMs: null, encodeMs: null, cache: null, etag: null, key: null,
	size: null, measures: {}, // from the glTF asset extras, in metres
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
const panel = new ParamPanel( $( '#panel' ), ( params, final ) => paramsChanged( params, final ), {
	onPreset: ( preset ) => changeTo( { ...preset.params } ),
	onVary: ( seed ) => vary( seed ),
} );
const pageHistory = new PageHistory( ( query ) => restore( query ) );
const downloads = new Downloads( $, viewer, ( error ) => failed( error, 'download', null ) );
const pose = new PosePanel( $, viewer, () => send() ); // "Rig" asks for the skinned model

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

// ---------------------------------------------------------------------------------
// URL state (history.js): ?recipe=<name>&<param>=<value>...&seed=<n>, or ?key=<content
// key> (a model's Content-Location stem), which opens that recipe with the key's
// parameters. Going back or forward in the page's history restores an entry's state.

function restore( query ) {

	const recipe = query.get( 'recipe' );
	if ( recipe !== state.recipe ) {

		if ( state.recipes.some( ( r ) => r.name === recipe ) ) loadRecipe( recipe, { query, replace: true } );
		return;

	}
	const { params } = paramsFromQuery( state.fields, state.params, query );
	changeTo( params, { seed: parseSeed( query.get( 'seed' ) ?? '' ) ?? null, replace: true } );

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

		const key = query.get( 'key' );
		try {

			query = await linkedQuery( key ) ?? query;

		} catch ( error ) {

			setStatus( failed( error, 'start', start ) );
			return;

		}
		if ( ! query.has( 'recipe' ) ) notes.push( `The server does not know the linked model ${key} (it may have restarted).` );

	}
	const wanted = query.get( 'recipe' );
	const known = state.recipes.some( ( recipe ) => recipe.name === wanted );
	if ( wanted && ! known ) notes.push( `The link names an unknown recipe "${wanted}".` );
	await loadRecipe( known ? wanted : state.recipes[ 0 ]?.name, { query: known ? query : null, notes, replace: true } );

}

/**
 * Open recipe `name`, its controls at the values in `query` (a link's), else the
 * defaults; `replace`: the URL entry is replaced (the page's first state, or a
 * restored one), else the new recipe is a step that undo goes back from.
 */
async function loadRecipe( name, { query = null, notes = [], replace = false } = {} ) {

	if ( ! name ) return;
	setStatus( 'loading' );
	let recipe, presets;
	try {

		[ recipe, presets ] = await Promise.all( [ getRecipe( name ), getPresets( name ) ] );

	} catch ( error ) {

		setStatus( failed( error, 'recipe', () => loadRecipe( name, { query, notes, replace } ) ) );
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
	const { params, unreadable } = query ? paramsFromQuery( state.fields, defaults, query ) : { params: defaults, unreadable: [] };
	state.params = params;
	state.seed = parseSeed( query?.get( 'seed' ) ?? '' ) ?? null;
	state.writeMode = replace ? 'replace' : null;
	state.linkNotes = unreadable.length ? [ ...notes, `Ignored unreadable values in the link: ${unreadable.join( ', ' )}` ] : notes;
	panel.build( recipe.title ?? recipe.name, state.fields, params, { groups: recipe.schema.groups, presets } );
	panel.tools.showSeed( state.seed );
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
	state.seed = null; // an edit leaves the variation
	state.linkNotes = [];
	if ( final ) send();
	else queue.later( () => nextJob( false ) );

}

/** Show and send `params` as one change (a preset, a variation of `seed`, a restored entry). */
function changeTo( params, { seed = null, replace = false } = {} ) {

	panel.setValues( params );
	panel.tools.showSeed( seed );
	Object.assign( state, { params, seed, linkNotes: [], writeMode: replace ? 'replace' : null } );
	send();

}

/**
 * The job for the current state, as it is sent (the URL follows what was sent: a
 * final change is an entry of the page's history, a provisional one its draft).
 */
function nextJob( final ) {

	pageHistory.write( queryOf( state.recipe, state.fields, state.params, { seed: state.seed } ), {
		final, replace: state.writeMode === 'replace',
	} );
	state.writeMode = null;
	const body = JSON.stringify( state.params );
	const rigged = pose.rigged;
	return { id: `${state.recipe}\n${body}\n${rigged}`, recipe: state.recipe, body, rigged };

}

const send = () => queue.send( nextJob( true ) );

/**
 * Show a variation near the current parameters drawn from `seed`. A draw the
 * recipe's rules refuse (422) is replaced by the seed's next draw, up to
 * VARY_ATTEMPTS; an edit in the meantime ends the search.
 */
async function vary( seed ) {

	const rng = mulberry32( seed );
	const base = { ...state.params };
	for ( let attempt = 0; attempt < VARY_ATTEMPTS; attempt += 1 ) {

		const params = varyParams( state.fields, base, rng );
		changeTo( params, { seed, replace: attempt > 0 } );
		const outcome = await ready;
		const refused = state.lastError instanceof HttpError && state.lastError.status === 422;
		if ( outcome !== 'error' || ! refused || state.params !== params ) return;

	}

}

async function generate( job ) {

	const options = job.rigged ? { animation: 'walk' } : {}; // the walk comes rigged
	const response = await postModel( job.recipe, job.body, 'glb', 'model/gltf-binary', options );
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
	pose.clear();
	viewer.setContent( gltf.scene, { frame: frameNext } );
	if ( job.rigged ) pose.show( gltf );
	document.body.classList.add( 'has-model' );
	frameNext = false;
	const { triangles, meshes, vertices: sceneVertices } = viewer.sceneStats();
	Object.assign( stats, { triangles, meshes, sceneVertices }, measuresOf( gltf.asset?.extras, viewer.bounds() ) );
	const associations = gltf.parser.associations;
	tree.show( gltf.scene, ( object ) => associations.get( object )?.nodes !== undefined );
	selectPart( state.selectedPart ? tree.find( state.selectedPart ) : null );

	state.shown = { recipe: job.recipe, params: JSON.parse( job.body ), key: stats.key, asset: gltf.asset };
	panel.showErrors( new Map(), state.linkNotes );
	hideBanner( 'error' );
	hideBanner( 'busy' );
	$( '#stats' ).textContent = statsText( stats );
	downloads.show( state.shown );
	return 'ready';

}

/**
 * Report a failed request and return the status to show. A lost server shows the
 * banner and, once it answers again, runs `retry` (the newest one of each `kind`);
 * a busy one runs it after its Retry-After; a 422 is shown at the controls.
 */
function failed( error, kind, retry ) {

	state.lastError = error;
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
// Controls outside the panel

$( '#recipe' ).addEventListener( 'change', ( event ) => loadRecipe( event.target.value ) );
for ( const button of document.querySelectorAll( '[data-view]' ) ) {

	button.addEventListener( 'click', () => viewer.setView( button.dataset.view ) );

}
$( '#wireframe' ).addEventListener( 'change', ( event ) => viewer.setWireframe( event.target.checked ) );
$( '#flat' ).addEventListener( 'change', ( event ) => viewer.setFlatShading( event.target.checked ) );
$( '#banner .close' ).addEventListener( 'click', () => hideBanner( 'error' ) );

// ---------------------------------------------------------------------------------
// Test hook

window.procmod = {
	state,
	stats,
	viewer,
	panel,
	tree,
	pose,
	history: pageHistory,
	/** Resolves with "ready" or "error" once no request is out or pending. */
	get ready() {

		return ready;

	},
	/** Select a part by name (null clears), as a click in the part tree would. */
	selectPart: ( name ) => selectPart( name === null ? null : tree.find( name ) ),
};

start();
