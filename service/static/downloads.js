// Downloads: each format's link points at the shown model's content address,
// GET /api/models/<key>.<ext> (a POST with ?format builds it again if the key is
// gone), and "PNG" saves a snapshot of the view (Viewer.snapshot).

import { fetchModel, modelUrl } from './client.js';

export const DOWNLOAD_FORMATS = [ 'glb', 'obj', 'stl', 'usdz' ];
const SNAPSHOT_SCALE = 2;

/** Save `blob` as `name` through a temporary link. */
function save( blob, name ) {

	const url = URL.createObjectURL( blob );
	Object.assign( document.createElement( 'a' ), { href: url, download: name } ).click();
	setTimeout( () => URL.revokeObjectURL( url ), 60_000 );

}

export class Downloads {

	/**
	 * @param {(selector: string) => HTMLElement} $ the page's query helper
	 * @param {import('./viewer.js').Viewer} viewer
	 * @param {(error: Error) => void} onError
	 */
	constructor( $, viewer, onError ) {

		this.shown = null;
		this.links = [ ...DOWNLOAD_FORMATS, 'png' ].map( ( format ) => [ format, $( `#download-${format}` ) ] );
		for ( const [ format, link ] of this.links ) {

			link.addEventListener( 'click', ( event ) => {

				event.preventDefault();
				if ( ! this.shown ) return;
				const done = format === 'png'
					? viewer.snapshot( SNAPSHOT_SCALE ).then( ( png ) => save( png, link.download ) )
					: fetchModel( this.shown, format ).then( async ( response ) => save( await response.blob(), link.download ) );
				done.catch( onError );

			} );

		}

	}

	/** Point the links at `shown` ({recipe, params, key}), the model in the view. */
	show( shown ) {

		this.shown = shown;
		const stem = `${shown.recipe}-${String( shown.key ).slice( 0, 12 )}`;
		for ( const [ format, link ] of this.links ) {

			if ( format !== 'png' ) link.href = modelUrl( shown.key, format );
			link.download = `${stem}.${format}`;
			link.removeAttribute( 'aria-disabled' );

		}

	}

}
