// Part tree: a nested list mirroring the glTF node hierarchy of the shown model, one
// button per named node (the model's parts), with the face count from node extras.
// Clicking a button reports the part; `select()` marks the current one.

/** A part's name as written in the glTF (the loader may sanitise `object.name`). */
export function partName( object ) {

	return object.userData.name ?? object.name;

}

export class PartTree {

	/**
	 * @param {HTMLElement} container element the list is drawn in
	 * @param {(object: import('three').Object3D|null) => void} onSelect
	 */
	constructor( container, onSelect ) {

		this.container = container;
		this.onSelect = onSelect;
		this.buttons = new Map();
		this.selected = null;

	}

	/**
	 * Draw the parts under `root` (the glTF scene). Objects that are not parts (the
	 * loader's wrappers, unnamed nodes) are skipped and their parts moved up.
	 * @param {import('three').Object3D} root
	 * @param {(object: import('three').Object3D) => boolean} isPart true for glTF nodes
	 */
	show( root, isPart ) {

		this.buttons.clear();
		this.selected = null;
		this.isPart = ( object ) => isPart( object ) && Boolean( partName( object ) );
		const list = this._list( root );
		this.container.replaceChildren( ...( list ? [ list ] : [] ) );

	}

	/** The part object of a mesh: the nearest ancestor (or itself) that has a button. */
	partOf( object ) {

		for ( let node = object; node; node = node.parent ) {

			if ( this.buttons.has( node ) ) return node;

		}
		return null;

	}

	/** The part named `name`, or null. */
	find( name ) {

		for ( const object of this.buttons.keys() ) {

			if ( partName( object ) === name ) return object;

		}
		return null;

	}

	select( object ) {

		this.buttons.get( this.selected )?.classList.remove( 'selected' );
		this.buttons.get( this.selected )?.setAttribute( 'aria-pressed', 'false' );
		this.selected = object;
		const button = this.buttons.get( object );
		if ( ! button ) return;
		button.classList.add( 'selected' );
		button.setAttribute( 'aria-pressed', 'true' );
		button.scrollIntoView( { block: 'nearest' } );

	}

	_list( node ) {

		const items = [];
		for ( const child of node.children ) {

			if ( ! this.isPart( child ) ) {

				const nested = this._list( child );
				if ( nested ) items.push( ...nested.children );
				continue;

			}
			const item = document.createElement( 'li' );
			const button = document.createElement( 'button' );
			button.type = 'button';
			button.className = 'part';
			const name = partName( child );
			button.dataset.part = name;
			button.setAttribute( 'aria-pressed', 'false' );
			const faces = child.userData.faces;
			button.textContent = name;
			if ( faces !== undefined ) {

				const count = document.createElement( 'span' );
				count.className = 'faces';
				count.textContent = faces.toLocaleString( 'en' );
				button.appendChild( count );

			}
			const labels = child.userData.labels;
			button.title = labels?.length ? `labels: ${labels.join( ', ' )}` : name;
			button.addEventListener( 'click', () => {

				this.onSelect( this.selected === child ? null : child );

			} );
			this.buttons.set( child, button );
			item.appendChild( button );
			const nested = this._list( child );
			if ( nested ) item.appendChild( nested );
			items.push( item );

		}
		if ( items.length === 0 ) return null;
		const list = document.createElement( 'ul' );
		list.append( ...items );
		return list;

	}

}
