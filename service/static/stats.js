// The stats line under the view: the model's size and the recipe's own measures (from
// the glTF asset extras the server writes: `size` {width, height, depth} and
// `measures` {name: metres}, in metres to the millimetre), then counts, build time
// and cache state.

const metres = ( value ) => value.toFixed( 3 );
const label = ( name ) => name.replaceAll( '_', ' ' );

/**
 * Size and measures of a model from its glTF `extras`; without a `size` there (bytes
 * written before the server recorded it) the size is the shown scene's `box` (THREE.Box3).
 * @returns {{size: {width, height, depth} | null, measures: object}}
 */
export function measuresOf( extras, box ) {

	let size = extras?.size ?? null;
	if ( ! size && box && ! box.isEmpty() ) {

		size = { width: box.max.x - box.min.x, height: box.max.y - box.min.y, depth: box.max.z - box.min.z };

	}
	return { size, measures: extras?.measures ?? {} };

}

/** The stats line's text for `stats` (see app.js: counts from headers and the scene). */
export function statsText( stats ) {

	const n = ( value ) => ( value === null ? '–' : value.toLocaleString( 'en' ) );
	const build = stats.buildMs === null ? ( stats.cache === 'hit' ? 'cached' : '–' ) : `${stats.buildMs.toFixed( 1 )} ms`;
	const parts = [];
	if ( stats.size ) {

		const { width, height, depth } = stats.size;
		parts.push( `${metres( width )} × ${metres( height )} × ${metres( depth )} m (w × h × d)` );

	}
	for ( const [ name, value ] of Object.entries( stats.measures ?? {} ) ) parts.push( `${label( name )} ${metres( value )} m` );
	parts.push( `${n( stats.faces )} faces`, `${n( stats.vertices )} vertices`, `${n( stats.triangles )} triangles`,
		`build ${build}`, `cache ${stats.cache ?? '–'}` );
	return parts.join( ' · ' );

}
