// The banner over the page: one message at a time, of a kind that says who may hide
// it: "lost" (server gone, probing), "busy" (a build still running) or "error".

const element = () => document.querySelector( '#banner' );

export function showBanner( kind, message ) {

	const banner = element();
	banner.className = kind;
	banner.querySelector( '.message' ).textContent = message;
	banner.hidden = false;

}

/** Hide the banner if it shows `kind` (any kind when none is given). */
export function hideBanner( kind ) {

	if ( ! kind || element().className === kind ) element().hidden = true;

}
