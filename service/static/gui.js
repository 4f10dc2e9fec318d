// Parameter panel: turns a recipe's pydantic JSON schema into lil-gui controls over a
// flat state object, one folder per parameter group (the schema's `groups`, each
// property's `group`; "Detail" starts folded). Numbers become sliders (min, max, step,
// unit), integers integer sliders, booleans checkboxes, enums dropdowns; each control
// carries its description as a tooltip and `data-param="<field>"` for tests, each
// folder `data-group`. Above the folders: a preset menu, the seed and a "Vary" button
// (tools.js). Dragging reports provisional changes; releasing, blurring or picking
// reports a final one. Validation messages from the server are shown under the
// control they name.

import GUI from 'lil-gui';
import { Tools } from './tools.js';

const FOLDED = new Set( [ 'Detail' ] );

/**
 * Flatten a pydantic v2 `model_json_schema()` into one descriptor per field.
 * @param {object} schema with `properties` and optional `$defs`
 * @returns {Array<{name, kind, title, description, unit, group, default, min, max, step, multipleOf, options}>}
 *   kind is "number" | "integer" | "boolean" | "enum" | "string"
 */
export function schemaFields( schema ) {

	const defs = schema.$defs ?? {};
	const deref = ( node ) => {

		if ( node.$ref ) {

			const target = defs[ node.$ref.split( '/' ).pop() ] ?? {};
			const { $ref, ...rest } = node;
			return { ...deref( target ), ...rest };

		}
		const alternatives = node.allOf ?? node.anyOf ?? node.oneOf;
		if ( alternatives ) {

			const choice = alternatives.find( ( alt ) => alt.type !== 'null' ) ?? {};
			const { allOf, anyOf, oneOf, ...rest } = node;
			return { ...deref( choice ), ...rest };

		}
		return node;

	};

	return Object.entries( schema.properties ?? {} ).map( ( [ name, raw ] ) => {

		const prop = deref( raw );
		const kind = prop.enum ? 'enum'
			: [ 'number', 'integer', 'boolean' ].includes( prop.type ) ? prop.type : 'string';
		const min = prop.minimum ?? prop.exclusiveMinimum;
		const max = prop.maximum ?? prop.exclusiveMaximum;
		let step = prop.step;
		if ( kind === 'integer' ) step = Math.max( 1, Math.round( step ?? 1 ) );
		else if ( kind === 'number' && step === undefined ) {

			step = min !== undefined && max !== undefined ? ( max - min ) / 100 : 0.01;

		}
		const fallback = { number: min ?? 0, integer: min ?? 0, boolean: false, enum: prop.enum?.[ 0 ], string: '' };
		return {
			name,
			kind,
			title: prop.title ?? name,
			description: prop.description ?? '',
			unit: prop.unit ?? '',
			group: prop.group ?? 'Parameters',
			default: prop.default ?? fallback[ kind ],
			min,
			max,
			step,
			multipleOf: prop.multipleOf,
			options: prop.enum,
		};

	} );

}

/** Parse a string (from a URL) into a field's value type; undefined if it does not parse. */
export function parseFieldValue( field, text ) {

	if ( field.kind === 'number' || field.kind === 'integer' ) {

		const value = Number( text );
		return text.trim() !== '' && Number.isFinite( value ) ? value : undefined;

	}
	if ( field.kind === 'boolean' ) return { true: true, false: false }[ text ];
	if ( field.kind === 'enum' ) return field.options.find( ( option ) => String( option ) === text );
	return text;

}

export class ParamPanel {

	/**
	 * @param {HTMLElement} container element the panel is placed in
	 * @param {(params: object, final: boolean) => void} onChange called on every edit;
	 *   final is false while a slider is being dragged or a number typed
	 * @param {{onPreset: (preset: object) => void, onVary: (seed: number) => void}} actions
	 *   of the tools above the folders (see tools.js)
	 */
	constructor( container, onChange, actions ) {

		this.container = container;
		this.onChange = onChange;
		this.actions = actions;
		this.gui = null;
		this.tools = null;
		this.fields = [];
		this.state = {};
		this.controllers = new Map();
		this.folders = new Map();

	}

	/**
	 * Replace the panel with controls for `fields`, starting from `values`: the tools
	 * (with `presets`), then one folder per group in `groups` order (the schema's
	 * `groups`; groups it leaves out follow in field order).
	 */
	build( title, fields, values, { groups = [], presets = [] } = {} ) {

		this.gui?.destroy();
		this.fields = fields;
		this.state = { ...values };
		this.controllers.clear();
		this.folders.clear();
		this.gui = new GUI( { container: this.container, title } );
		this.gui.domElement.id = 'param-panel';
		this.general = document.createElement( 'div' );
		this.general.className = 'param-error general';
		this.general.id = 'param-errors';
		this.general.hidden = true;
		this.gui.$children.before( this.general );
		this.tools = new Tools( this.gui, presets, this.actions );
		this.tools.match( this.state );

		const order = [ ...new Set( [ ...groups, ...fields.map( ( field ) => field.group ) ] ) ];
		for ( const group of order ) {

			const members = fields.filter( ( field ) => field.group === group );
			if ( members.length === 0 ) continue;
			const folder = this.gui.addFolder( group );
			folder.domElement.dataset.group = group;
			if ( FOLDED.has( group ) ) folder.close();
			this.folders.set( group, folder );
			for ( const field of members ) this._addControl( folder, field );

		}

		const reset = this.gui.add( { reset: () => this.reset() }, 'reset' ).name( 'Reset to defaults' );
		reset.domElement.id = 'reset-params';
		reset.domElement.title = 'Set every parameter back to its default value';

	}

	/** A copy of the current parameter values. */
	get values() {

		return { ...this.state };

	}

	/** The recipe's defaults. */
	defaults() {

		return Object.fromEntries( this.fields.map( ( field ) => [ field.name, field.default ] ) );

	}

	/** Set every parameter to its default and report one final change. */
	reset() {

		this.setValues( this.defaults() );
		this.onChange( this.values, true );

	}

	/** Show `values` in the controls (and the preset they match) without reporting a change. */
	setValues( values ) {

		Object.assign( this.state, values );
		this.controllers.forEach( ( controller ) => controller.updateDisplay() );
		this.tools?.match( this.state );

	}

	/** Open every folder (or close the folded ones again), as a user would to see them all. */
	openFolders( open = true ) {

		for ( const [ group, folder ] of this.folders ) folder.open( open || ! FOLDED.has( group ) );

	}

	/**
	 * Show validation messages.
	 * @param {Map<string, string>} byField message per field name
	 * @param {string[]} general messages that name no field
	 */
	showErrors( byField, general ) {

		this.clearErrors();
		for ( const [ name, message ] of byField ) {

			const controller = this.controllers.get( name );
			const note = document.createElement( 'div' );
			note.className = 'param-error';
			note.dataset.errorFor = name;
			note.setAttribute( 'role', 'alert' );
			note.textContent = message;
			controller.domElement.classList.add( 'invalid' );
			controller.domElement.appendChild( note );

		}
		this.general.textContent = general.join( '\n' );
		this.general.hidden = general.length === 0;

	}

	clearErrors() {

		for ( const controller of this.controllers.values() ) {

			controller.domElement.classList.remove( 'invalid' );
			controller.domElement.querySelector( '.param-error' )?.remove();

		}
		if ( this.general ) this.general.hidden = true;

	}

	_addControl( folder, field ) {

		let controller;
		if ( field.kind === 'enum' ) controller = folder.add( this.state, field.name, field.options );
		else if ( field.kind === 'number' || field.kind === 'integer' ) {

			controller = folder.add( this.state, field.name, field.min, field.max, field.step );

		} else controller = folder.add( this.state, field.name );

		controller.name( field.title );
		const root = controller.domElement;
		root.id = `param-${field.name}`;
		root.dataset.param = field.name;
		root.dataset.kind = field.kind;
		const input = controller.$input ?? controller.$select;
		input?.setAttribute( 'name', field.name );

		if ( field.kind === 'number' || field.kind === 'integer' ) {

			const unit = document.createElement( 'span' );
			unit.className = 'unit';
			unit.textContent = field.unit;
			controller.$widget.appendChild( unit );

		}
		const range = field.min !== undefined && field.max !== undefined
			? ` [${field.min} – ${field.max}${field.unit ? ' ' + field.unit : ''}]` : '';
		root.title = `${field.description || field.title}${range}`;

		controller.onChange( () => this.onChange( this.values, false ) );
		controller.onFinishChange( () => {

			this.tools.match( this.state );
			this.onChange( this.values, true );

		} );
		this.controllers.set( field.name, controller );

	}

}
