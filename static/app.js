// App wiring: loads the recipe list and schemas from the service, builds the parameter
// panel, posts parameters and shows the returned GLB, keeps the URL in step with the
// state, shows stats and errors, and exposes `window.procmod` for browser tests.
//
// Regeneration is single-flight with a latest-wins slot: while one request is out,
// newer edits overwrite one pending request, sent when the first returns. So responses
// arrive in request order and an out-of-date model can never replace a newer one, and
// a dragged slider cannot flood the server.

import { ParamPanel, parseFieldValue, schemaFields } from './gui.js';
import { PartTree, partName } from './parts.js';
import { Viewer, disposeObject } from './viewer.js';

const DEBOUNCE_MS = 150;
const REQUEST_TIMEOUT_MS = 60_000;
const RETRY_MIN_MS = 1_000;
const RETRY_MAX_MS = 10_000;
const LOST_STATUSES = new Set( [ 502, 503, 504 ] );
const DOWNLOAD_FORMATS = [ 'glb', 'obj', 'stl' ];

const $ = ( selector ) => document.querySelector( selector );
const api = ( path ) => new URL( `api/${path}`, document.baseURI ).href;
const sleep = ( ms ) => new Promise( ( resolve ) => setTimeout( resolve, ms ) );

/** The server could not be reached, or a proxy in front of it says it is down. */
class ServerLost extends Error {}

/** The server is up but the build outlived its request timeout (503 with a JSON detail). */
class ServerBusy extends Error {

	constructor( detail, retryAfter ) {

		super( detail );
		this.retryAfter = retryAfter;

	}

}

/** The server answered with an error status; `detail` is the body's `detail`. */
class HttpError extends Error {

	constructor( status, detail ) {

		super( typeof detail === 'string' ? detail : `HTTP ${status}` );
		this.status = status;
		this.detail = detail;

	}

}

async function request( url, options = {} ) {

	let response;
	try {

		response = await fetch( url, { ...options, signal: AbortSignal.timeout( REQUEST_TIMEOUT_MS ) } );

	} catch ( error ) {

		throw new ServerLost( error.name === 'TimeoutError'
			? `no answer in ${REQUEST_TIMEOUT_MS / 1000} s` : 'cannot connect' );

	}
	if ( response.ok ) return response;
	let detail;
	try {

		detail = ( await response.json() ).detail;

	} catch { /* not JSON: a proxy's page, or none */ }
	if ( response.status === 503 && detail !== undefined ) {

		throw new ServerBusy( String( detail ), Number( response.headers.get( 'Retry-After' ) ) || RETRY_MIN_MS / 1000 );

	}
	if ( LOST_STATUSES.has( response.status ) ) throw new ServerLost( `HTTP ${response.status}` );
	throw new HttpError( response.status, detail ?? response.statusText );

}

/** `Server-Timing: build;dur=12.3, encode;dur=4.5` → {build: 12.3, encode: 4.5}. */
function parseServerTiming( header ) {

	const timings = {};
	for ( const metric of ( header ?? '' ).split( ',' ) ) {

		const [ name, ...fields ] = metric.trim().split( ';' );
		const dur = fields.map( ( f ) => f.trim() ).find( ( f ) => f.startsWith( 'dur=' ) );
		if ( name && dur ) timings[ name ] = Number( dur.slice( 4 ) );

	}
	return timings;

}

/** The content key of a response: ETag without quotes, else the Content-Location stem. */
function contentKey( headers ) {

	const etag = headers.get( 'ETag' )?.replace( /^W\//, '' ).replace( /"/g, '' );
	if ( etag ) return etag;
	const location = headers.get( 'Content-Location' );
	return location ? location.split( '/' ).pop().replace( /\.[^.]+$/, '' ) : null;

}

const optionalInt = ( text ) => ( text === null ? null : Number( text ) );

// ---------------------------------------------------------------------------------
// State

const state = {
	recipes: [], // from GET /api/recipes
	recipe: null, // name of the chosen recipe
	version: null, // its version
	params: {}, // current control values
	shown: null, // {recipe, params, key} of the model in the view
	selectedPart: null, // name of the selected part
};

const stats = {
	faces: null, vertices: null, // from the server's headers
	triangles: 0, meshes: 0, sceneVertices: 0, // counted in the three.js scene
	buildMs: null, encodeMs: null, cache: null, etag: null, key: null,
};

let fields = [];
let linkNotes = []; // problems with the opened link, shown until the user edits
let generation = 0; // bumped on each recipe load; a job from an older one is dropped
let frameNext = true; // frame the camera on the first model of a recipe
let pending = null; // the newest unsent job: {recipe, body, generation}
let inFlight = false;
let lastJob = null; // "recipe\nbody" of the last job sent, to skip repeats
let debounce = null; // timer of a provisional change waiting to be sent
let outcome = 'ready';
let settle = null;
let ready = null;
let probing = false; // waitForServer's loop is running
const resumes = new Map(); // what to redo once the server answers again, by kind

function setStatus( status ) {

	document.body.dataset.status = status;
	if ( status === 'loading' ) {

		if ( ! settle ) ready = new Promise( ( resolve ) => ( settle = resolve ) );

	} else if ( settle ) {

		settle( status );
		settle = null;

	}

}

// ---------------------------------------------------------------------------------
// Views

const viewer = new Viewer( $( '#view' ), { onPick: ( mesh ) => selectPart( tree.partOf( mesh ) ) } );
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
// URL state: ?recipe=<name>&<param>=<value>...

function writeUrl() {

	const query = new URLSearchParams( { recipe: state.recipe } );
	for ( const field of fields ) query.set( field.name, String( state.params[ field.name ] ) );
	history.replaceState( null, '', `${location.pathname}?${query}` );

}

/** Parameters named in the URL that parse for their field; the rest keep defaults. */
function paramsFromUrl( defaults ) {

	const query = new URLSearchParams( location.search );
	const params = { ...defaults };
	const unreadable = [];
	for ( const field of fields ) {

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

		state.recipes = await ( await request( api( 'recipes' ) ) ).json();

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
	const wanted = new URLSearchParams( location.search ).get( 'recipe' );
	const known = state.recipes.some( ( recipe ) => recipe.name === wanted );
	const notes = wanted && ! known ? [ `The link names an unknown recipe "${wanted}".` ] : [];
	await loadRecipe( known ? wanted : state.recipes[ 0 ]?.name, { fromUrl: known, notes } );

}

async function loadRecipe( name, { fromUrl = false, notes = [] } = {} ) {

	if ( ! name ) return;
	setStatus( 'loading' );
	let recipe;
	try {

		recipe = await ( await request( api( `recipes/${encodeURIComponent( name )}` ) ) ).json();

	} catch ( error ) {

		setStatus( failed( error, 'recipe', () => loadRecipe( name, { fromUrl, notes } ) ) );
		return;

	}
	generation += 1;
	clearTimeout( debounce );
	debounce = null;
	pending = null;
	lastJob = null;
	frameNext = true;
	state.recipe = recipe.name;
	state.version = recipe.version;
	state.selectedPart = null;
	$( '#recipe' ).value = recipe.name;
	$( '#recipe-description' ).textContent = recipe.description ?? '';
	fields = schemaFields( recipe.schema );
	const defaults = Object.fromEntries( fields.map( ( field ) => [ field.name, field.default ] ) );
	const { params, unreadable } = fromUrl ? paramsFromUrl( defaults ) : { params: defaults, unreadable: [] };
	state.params = params;
	linkNotes = unreadable.length ? [ ...notes, `Ignored unreadable values in the link: ${unreadable.join( ', ' )}` ] : notes;
	panel.build( recipe.title ?? recipe.name, fields, params );
	panel.showErrors( new Map(), linkNotes );
	send();

}

/**
 * Queue a request for `params`. A final change goes at once; provisional ones (a
 * slider being dragged) are coalesced: the newest is sent DEBOUNCE_MS after the first
 * of a burst, so a long drag still updates the model as it goes.
 */
function paramsChanged( params, final ) {

	state.params = params;
	linkNotes = [];
	if ( final ) {

		clearTimeout( debounce );
		debounce = null;
		send();

	} else {

		setStatus( 'loading' );
		debounce ??= setTimeout( () => {

			debounce = null;
			send();

		}, DEBOUNCE_MS );

	}

}

function send() {

	writeUrl();
	pending = { recipe: state.recipe, body: JSON.stringify( state.params ), generation };
	if ( ! inFlight ) pump();

}

async function pump() {

	while ( pending ) {

		const job = pending;
		pending = null;
		const id = `${job.recipe}\n${job.body}`;
		if ( id === lastJob ) continue;
		lastJob = id;
		inFlight = true;
		setStatus( 'loading' );
		try {

			outcome = await generate( job );

		} catch ( error ) {

			if ( ! ( error instanceof HttpError ) ) lastJob = null; // worth sending again
			// A retry sends the current parameters, never this job's (they may be older).
			outcome = failed( error, 'model', () => job.generation === generation && send() );

		}
		inFlight = false;

	}
	if ( ! debounce ) setStatus( outcome ); // else a provisional change is still to come

}

async function generate( job ) {

	const url = api( `recipes/${encodeURIComponent( job.recipe )}/model?format=glb` );
	const response = await request( url, {
		method: 'POST',
		headers: { 'Content-Type': 'application/json', Accept: 'model/gltf-binary' },
		body: job.body,
	} );
	const bytes = await response.arrayBuffer();
	let gltf;
	try {

		gltf = await viewer.parse( bytes );

	} catch ( error ) {

		throw new Error( `could not read the model the server sent: ${error.message}` );

	}
	if ( job.generation !== generation ) {

		disposeObject( gltf.scene ); // the recipe changed while this was out
		return outcome;

	}

	const headers = response.headers;
	const timings = parseServerTiming( headers.get( 'Server-Timing' ) );
	stats.faces = optionalInt( headers.get( 'X-Face-Count' ) );
	stats.vertices = optionalInt( headers.get( 'X-Vertex-Count' ) );
	stats.buildMs = timings.build ?? null;
	stats.encodeMs = timings.encode ?? null;
	stats.cache = headers.get( 'X-Cache' );
	stats.etag = headers.get( 'ETag' );
	stats.key = contentKey( headers );

	viewer.setContent( gltf.scene, { frame: frameNext } );
	document.body.classList.add( 'has-model' );
	frameNext = false;
	const scene = viewer.sceneStats();
	stats.triangles = scene.triangles;
	stats.meshes = scene.meshes;
	stats.sceneVertices = scene.vertices;
	const associations = gltf.parser.associations;
	tree.show( gltf.scene, ( object ) => associations.get( object )?.nodes !== undefined );
	selectPart( state.selectedPart ? tree.find( state.selectedPart ) : null );

	state.shown = { recipe: job.recipe, params: JSON.parse( job.body ), key: stats.key, asset: gltf.asset };
	panel.showErrors( new Map(), linkNotes );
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
		resumes.set( kind, retry );
		waitForServer();

	} else if ( error instanceof HttpError && error.status === 422 ) {

		showValidation( error.detail );

	} else {

		showBanner( 'error', error instanceof HttpError ? `Server error ${error.status}: ${error.message}` : error.message );
		console.error( error );

	}
	return 'error';

}

function waitForServer() {

	if ( probing ) return;
	probing = true;
	( async () => {

		for ( let delay = RETRY_MIN_MS; ; delay = Math.min( 2 * delay, RETRY_MAX_MS ) ) {

			await sleep( delay );
			try {

				await request( api( 'recipes' ), { cache: 'no-store' } );
				break;

			} catch { /* still gone */ }

		}
		probing = false;
		hideBanner( 'lost' );
		const actions = [ ...resumes.values() ];
		resumes.clear();
		for ( const action of actions ) action?.();

	} )();

}

/** The field name that occurs first in `message` as a whole word, or undefined. */
function firstNamed( message, names ) {

	let best;
	let bestAt = Infinity;
	for ( const name of names ) {

		const at = message.search( new RegExp( `\\b${name}\\b` ) );
		if ( at >= 0 && at < bestAt ) [ best, bestAt ] = [ name, at ];

	}
	return best;

}

/**
 * Put 422 messages next to the controls they name (by `loc`, or for a model-level
 * error the first field named in the message); the rest at the panel's top.
 */
function showValidation( detail ) {

	const names = new Set( fields.map( ( field ) => field.name ) );
	const byField = new Map();
	const general = [];
	const add = ( name, message ) => byField.set( name, byField.has( name ) ? `${byField.get( name )}; ${message}` : message );
	for ( const item of Array.isArray( detail ) ? detail : [ { msg: String( detail ) } ] ) {

		const loc = item.loc ?? [];
		const name = loc.find( ( part ) => names.has( part ) ) ?? ( loc.length <= 1 ? firstNamed( item.msg, names ) : undefined );
		if ( name ) add( name, item.msg );
		else general.push( loc.length > 1 ? `${loc.slice( 1 ).join( '.' )}: ${item.msg}` : item.msg );

	}
	panel.showErrors( byField, [ ...linkNotes, ...general ] );

}

// ---------------------------------------------------------------------------------
// Downloads: GET /api/models/<key>.<ext>, or a POST with ?format if the key is gone.

function updateDownloads() {

	for ( const format of DOWNLOAD_FORMATS ) {

		const link = $( `#download-${format}` );
		link.href = api( `models/${state.shown.key}.${format}` );
		link.download = `${state.shown.recipe}-${String( state.shown.key ).slice( 0, 12 )}.${format}`;
		link.removeAttribute( 'aria-disabled' );

	}

}

async function download( format, link ) {

	const shown = state.shown;
	let response = null;
	try {

		try {

			if ( shown.key ) response = await request( link.href );

		} catch ( error ) {

			if ( ! ( error instanceof HttpError && error.status === 404 ) ) throw error;

		}
		response ??= await request( api( `recipes/${encodeURIComponent( shown.recipe )}/model?format=${format}` ), {
			method: 'POST',
			headers: { 'Content-Type': 'application/json' },
			body: JSON.stringify( shown.params ),
		} );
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
