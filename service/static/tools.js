// The tools above the parameter folders: a preset menu (the recipe's named parameter
// sets, GET /api/recipes/<name>/presets), the seed of the variation shown and a
// "Vary" button. A preset is only parameters; the menu shows the preset the current
// values equal, else "custom". Vary uses the seed in the box when it was typed there;
// pressed again (the box still shows the seed of the variation on screen) it draws a
// new one, so each press gives another variation and a typed seed reproduces one.

import { parseSeed, randomSeed } from './vary.js';

const CUSTOM = '(custom)';

export class Tools {

	/**
	 * @param {import('lil-gui').GUI} gui the panel's root
	 * @param {Array<{name: string, params: object}>} presets
	 * @param {{onPreset: (preset: object) => void, onVary: (seed: number) => void}} actions
	 */
	constructor( gui, presets, { onPreset, onVary } ) {

		this.presets = presets;
		this.state = { preset: CUSTOM, seed: '', vary: () => onVary( this.nextSeed() ) };
		this.shownSeed = null;

		const names = [ CUSTOM, ...presets.map( ( preset ) => preset.name ) ];
		this.preset = gui.add( this.state, 'preset', names ).name( 'Preset' );
		this.preset.domElement.id = 'preset';
		this.preset.domElement.title = presets.length
			? 'Start from a named parameter set' : 'This recipe has no presets';
		this.preset.$select.setAttribute( 'name', 'preset' );
		if ( ! presets.length ) this.preset.disable();
		this.preset.onChange( ( name ) => {

			const preset = presets.find( ( p ) => p.name === name );
			if ( preset ) onPreset( preset );

		} );

		this.seed = gui.add( this.state, 'seed' ).name( 'Seed' );
		this.seed.domElement.id = 'seed';
		this.seed.domElement.title = 'Seed of the variation shown; type one to reproduce a variation';
		this.seed.$input.setAttribute( 'name', 'seed' );
		this.seed.$input.setAttribute( 'inputmode', 'numeric' );

		const vary = gui.add( this.state, 'vary' ).name( 'Vary' );
		vary.domElement.id = 'vary';
		vary.domElement.title = 'A new parameter set near the current one, drawn from the seed';

	}

	/** The seed a press of Vary uses: the typed one, else (none, or the one shown) a new one. */
	nextSeed() {

		const typed = parseSeed( this.state.seed );
		const seed = typed === undefined || typed === this.shownSeed ? randomSeed() : typed;
		this.state.seed = String( seed );
		this.seed.updateDisplay();
		return seed;

	}

	/** Show `seed` as the seed of the variation on screen (null: none). */
	showSeed( seed ) {

		this.shownSeed = seed;
		this.state.seed = seed === null ? '' : String( seed );
		this.seed.updateDisplay();

	}

	/** Show the preset whose parameters equal `params`, else "custom". */
	match( params ) {

		const same = ( preset ) => Object.entries( preset.params ).every( ( [ k, v ] ) => params[ k ] === v );
		this.state.preset = this.presets.find( same )?.name ?? CUSTOM;
		this.preset.updateDisplay();

	}

}
