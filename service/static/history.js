// URL state and undo: the page's query is ?recipe=<name>&<param>=<value>...[&seed=<n>],
// and every parameter change is an entry of the browser's own history, so Back and
// Forward, and Ctrl+Z / Ctrl+Shift+Z (or Ctrl+Y), step through the changes. A drag
// is one entry: its provisional writes replace a draft entry that the final write
// completes. Each entry's state holds its index, so undo stops at the page's first
// entry instead of leaving the page.

import { parseFieldValue } from './gui.js';

/** The query for `recipe` at `params` (one value per field), with `extra` ({seed}) after. */
export function queryOf( recipe, fields, params, extra = {} ) {

	const query = new URLSearchParams( { recipe } );
	for ( const field of fields ) query.set( field.name, String( params[ field.name ] ) );
	for ( const [ name, value ] of Object.entries( extra ) ) {

		if ( value !== undefined && value !== null ) query.set( name, String( value ) );

	}
	return query;

}

/** Parameters named in `query` that parse for their field; the rest keep `defaults`. */
export function paramsFromQuery( fields, defaults, query ) {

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

const isTextInput = ( target ) => target?.isContentEditable
	|| ( target?.tagName === 'INPUT' && ! [ 'checkbox', 'radio', 'range', 'button' ].includes( target.type ) )
	|| target?.tagName === 'TEXTAREA';

export class PageHistory {

	/**
	 * @param {(query: URLSearchParams) => void} onRestore called with the query of the
	 *   entry the user went back or forward to
	 */
	constructor( onRestore ) {

		this.onRestore = onRestore;
		if ( ! history.state?.procmod ) this._write( 'replace', location.search.slice( 1 ), false, 0 );
		addEventListener( 'popstate', ( event ) => {

			if ( event.state?.procmod ) this.onRestore( new URLSearchParams( location.search ) );

		} );
		// capture: lil-gui's controls stop the keys pressed in them from bubbling
		addEventListener( 'keydown', ( event ) => this._key( event ), { capture: true } );

	}

	/** Index of the current entry (0: the first of this page). */
	get index() {

		return history.state?.procmod?.index ?? 0;

	}

	/**
	 * Show `query` in the address bar. A final write after a provisional one completes
	 * its draft entry; a change from a completed entry pushes a new one (`replace`
	 * forces replacing it: a retry of the same change, or the page's first state).
	 */
	write( query, { final = true, replace = false } = {} ) {

		const text = query.toString();
		const entry = history.state?.procmod;
		const same = text === location.search.slice( 1 );
		if ( replace || entry?.draft || same ) this._write( 'replace', text, ! final && ( ! same || entry?.draft ), this.index );
		else this._write( 'push', text, ! final, this.index + 1 );

	}

	undo() {

		if ( this.index > 0 ) history.back();

	}

	redo() {

		history.forward();

	}

	_write( how, text, draft, index ) {

		const url = `${location.pathname}${text ? `?${text}` : ''}${location.hash}`;
		const state = { procmod: { index, draft } };
		if ( how === 'push' ) history.pushState( state, '', url );
		else history.replaceState( state, '', url );

	}

	_key( event ) {

		if ( ! ( event.ctrlKey || event.metaKey ) || event.altKey || isTextInput( event.target ) ) return;
		const key = event.key.toLowerCase();
		if ( key === 'z' && ! event.shiftKey ) this.undo();
		else if ( ( key === 'z' && event.shiftKey ) || key === 'y' ) this.redo();
		else return;
		event.preventDefault();

	}

}
