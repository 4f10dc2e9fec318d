// Variations: a new parameter set near the current one, drawn from a seed. Pure
// functions, no page: `mulberry32(seed)` is a small deterministic PRNG (the same seed
// gives the same numbers in every browser), and `varyParams` moves each numeric field
// by up to a fraction of its range, clamped to its bounds, integers rounded and kept
// on their `multipleOf`. Level-of-detail fields (group "Detail") and non-numeric ones
// are kept, so a variation changes the shape, not the cost.

export const VARY_FRACTION = 0.15;
export const DETAIL_GROUP = 'Detail';
export const MAX_SEED = 2 ** 32 - 1;

/** A PRNG over 32-bit `seed`: returns a function giving floats in [0, 1). */
export function mulberry32( seed ) {

	let a = seed >>> 0;
	return () => {

		a = ( a + 0x6D2B79F5 ) >>> 0;
		let t = a;
		t = Math.imul( t ^ ( t >>> 15 ), t | 1 );
		t ^= t + Math.imul( t ^ ( t >>> 7 ), t | 61 );
		return ( ( t ^ ( t >>> 14 ) ) >>> 0 ) / 4294967296;

	};

}

/** A fresh seed for a new variation (not reproducible itself: it is shown and kept). */
export const randomSeed = () => Math.floor( Math.random() * MAX_SEED );

/** Whether `text` is a seed: an integer from 0 to MAX_SEED. */
export function parseSeed( text ) {

	const value = Number( text );
	return String( text ).trim() !== '' && Number.isInteger( value ) && value >= 0 && value <= MAX_SEED ? value : undefined;

}

/** Whether a field takes part in variations. */
export const varies = ( field ) => ( field.kind === 'number' || field.kind === 'integer' )
	&& field.group !== DETAIL_GROUP && field.min !== undefined && field.max !== undefined && field.max > field.min;

/**
 * One draw: `params` with each varying field moved by a uniform amount in
 * ±fraction × (max − min), clamped to [min, max]; integers rounded to their step
 * (`multipleOf`, else 1) within the bounds. Draws one number per varying field, in
 * field order, so a seed's draws are the same for the same recipe.
 * @param {Array<object>} fields descriptors from `schemaFields`
 * @param {object} params the current values
 * @param {() => number} rng from `mulberry32`
 */
export function varyParams( fields, params, rng, fraction = VARY_FRACTION ) {

	const out = { ...params };
	for ( const field of fields ) {

		if ( ! varies( field ) ) continue;
		const span = field.max - field.min;
		let value = params[ field.name ] + ( 2 * rng() - 1 ) * fraction * span;
		value = Math.min( field.max, Math.max( field.min, value ) );
		if ( field.kind === 'integer' ) {

			const step = field.multipleOf ?? 1;
			const lo = Math.ceil( field.min / step ) * step;
			const hi = Math.floor( field.max / step ) * step;
			value = Math.min( hi, Math.max( lo, Math.round( value / step ) * step ) );

		} else value = Number( value.toPrecision( 6 ) ); // short in the URL, well inside the bounds
		out[ field.name ] = value;

	}
	return out;

}
