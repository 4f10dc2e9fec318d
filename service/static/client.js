// HTTP client of the procmod service: requests with a timeout and the errors they end
// in, what a model response's headers say (Server-Timing, content key, counts), where
// a 422's items point (their `loc`), and the wait for a lost server to come back.
// It knows nothing of the page: app.js decides what to show.

const REQUEST_TIMEOUT_MS = 60_000;
const RETRY_MIN_MS = 1_000;
const RETRY_MAX_MS = 10_000;
const LOST_STATUSES = new Set( [ 502, 503, 504 ] );

const sleep = ( ms ) => new Promise( ( resolve ) => setTimeout( resolve, ms ) );

/** The absolute URL of `api/<path>`, relative to the page (so a path prefix works). */
export const api = ( path ) => new URL( `api/${path}`, document.baseURI ).href;

/** The server could not be reached, or a proxy in front of it says it is down. */
export class ServerLost extends Error {}

/** The server is up but the build outlived its request timeout (503 with a JSON detail). */
export class ServerBusy extends Error {

	constructor( detail, retryAfter ) {

		super( detail );
		this.retryAfter = retryAfter;

	}

}

/** The server answered with an error status; `detail` is the body's `detail`. */
export class HttpError extends Error {

	constructor( status, detail ) {

		super( typeof detail === 'string' ? detail : `HTTP ${status}` );
		this.status = status;
		this.detail = detail;

	}

}

/** `fetch` with a timeout; resolves with an ok response, else throws one of the errors above. */
export async function request( url, options = {} ) {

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

/** GET /api/recipes: the catalogue, [{name, title, description, version}]. */
export async function getRecipes() {

	return ( await request( api( 'recipes' ) ) ).json();

}

/** GET /api/recipes/<name>: one recipe with the JSON schema of its parameters. */
export async function getRecipe( name ) {

	return ( await request( api( `recipes/${encodeURIComponent( name )}` ) ) ).json();

}

/** GET /api/recipes/<name>/presets: its named parameter sets, [{name, params, key}]. */
export async function getPresets( name ) {

	return ( await request( api( `recipes/${encodeURIComponent( name )}/presets` ) ) ).json();

}

/** GET /api/models/<key>.json: what a content key stands for, {key, recipe, version, params}. */
export async function getModelSource( key ) {

	return ( await request( api( `models/${encodeURIComponent( key )}.json` ) ) ).json();

}

/**
 * The recipe and parameters behind content key `key`, as a viewer query
 * (?recipe=...&<param>=...); null when the server does not know the key (404).
 */
export async function linkedQuery( key ) {

	try {

		const source = await getModelSource( key );
		const values = Object.entries( source.params ).map( ( [ name, value ] ) => [ name, String( value ) ] );
		return new URLSearchParams( [ [ 'recipe', source.recipe ], ...values ] );

	} catch ( error ) {

		if ( error instanceof HttpError && error.status === 404 ) return null;
		throw error;

	}

}

/** The content address of a result: /api/models/<key>.<format>. */
export const modelUrl = ( key, format ) => api( `models/${key}.${format}` );

/** POST `body` (JSON text) to recipe `recipe`'s build route; resolves with the model response. */
export function postModel( recipe, body, format, accept = undefined, options = {} ) {

	const headers = { 'Content-Type': 'application/json', ...( accept ? { Accept: accept } : {} ) };
	const query = new URLSearchParams( { format, ...options } );
	const url = api( `recipes/${encodeURIComponent( recipe )}/model?${query}` );
	return request( url, { method: 'POST', headers, body } );

}

/**
 * The model `key` in `format` from its content address, or, when the server no longer
 * knows the key (404), built again from `recipe` at `params`; resolves with the response.
 */
export async function fetchModel( { key, recipe, params }, format ) {

	try {

		if ( key ) return await request( modelUrl( key, format ) );

	} catch ( error ) {

		if ( ! ( error instanceof HttpError && error.status === 404 ) ) throw error;

	}
	return postModel( recipe, JSON.stringify( params ), format );

}

/** `Server-Timing: build;dur=12.3, encode;dur=4.5` → {build: 12.3, encode: 4.5}. */
export function parseServerTiming( header ) {

	const timings = {};
	for ( const metric of ( header ?? '' ).split( ',' ) ) {

		const [ name, ...fields ] = metric.trim().split( ';' );
		const dur = fields.map( ( f ) => f.trim() ).find( ( f ) => f.startsWith( 'dur=' ) );
		if ( name && dur ) timings[ name ] = Number( dur.slice( 4 ) );

	}
	return timings;

}

/**
 * The content key of a response: the stem of its Content-Location, /api/models/<key>.<ext>
 * (the ETag names the representation, "<key>.<ext>", so it differs per format).
 */
export function contentKey( headers ) {

	const location = headers.get( 'Content-Location' );
	return location ? location.split( '/' ).pop().replace( /\.[^.]+$/, '' ) : null;

}

const optionalInt = ( text ) => ( text === null ? null : Number( text ) );

/** What a model response's headers say about it: counts, timings, cache, ETag and key. */
export function modelStats( headers ) {

	const timings = parseServerTiming( headers.get( 'Server-Timing' ) );
	return {
		faces: optionalInt( headers.get( 'X-Face-Count' ) ),
		vertices: optionalInt( headers.get( 'X-Vertex-Count' ) ),
		buildMs: timings.build ?? null,
		encodeMs: timings.encode ?? null,
		cache: headers.get( 'X-Cache' ),
		etag: headers.get( 'ETag' ),
		key: contentKey( headers ),
	};

}

/**
 * Sort a 422's `detail` by the field its `loc` names (`["body", name]`, one of `names`):
 * `byField` maps a field to its messages joined, `general` lists the rest.
 */
export function fieldErrors( detail, names ) {

	const byField = new Map();
	const general = [];
	for ( const item of Array.isArray( detail ) ? detail : [ { msg: String( detail ) } ] ) {

		const loc = item.loc ?? [];
		const name = loc.find( ( part ) => names.has( part ) );
		if ( name ) byField.set( name, byField.has( name ) ? `${byField.get( name )}; ${item.msg}` : item.msg );
		else general.push( loc.length > 1 ? `${loc.slice( 1 ).join( '.' )}: ${item.msg}` : item.msg );

	}
	return { byField, general };

}

/**
 * Waits for a lost server: `retry(kind, action)` probes the recipe catalogue with a
 * doubling delay until it answers, then calls `onBack` and runs the newest action of
 * each kind.
 */
export class Reconnect {

	constructor( onBack = () => {} ) {

		this.onBack = onBack;
		this.actions = new Map();
		this.probing = false;

	}

	retry( kind, action ) {

		this.actions.set( kind, action );
		if ( ! this.probing ) this._probe();

	}

	async _probe() {

		this.probing = true;
		for ( let delay = RETRY_MIN_MS; ; delay = Math.min( 2 * delay, RETRY_MAX_MS ) ) {

			await sleep( delay );
			try {

				await request( api( 'recipes' ), { cache: 'no-store' } );
				break;

			} catch { /* still gone */ }

		}
		this.probing = false;
		this.onBack();
		const actions = [ ...this.actions.values() ];
		this.actions.clear();
		for ( const action of actions ) action?.();

	}

}
