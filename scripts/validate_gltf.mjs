// Validate glTF files with the Khronos glTF-Validator (npm `gltf-validator`).
//
//   node scripts/validate_gltf.mjs a.glb b.gltf ...
//
// Prints one JSON object: per file the counts of errors, warnings, infos and hints
// plus the error and warning messages. Exits 1 when any file has an error or a
// warning (or cannot be read), 2 on a usage error.

import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';

const require = createRequire( import.meta.url );
const validator = require( 'gltf-validator' );

const files = process.argv.slice( 2 );
if ( files.length === 0 ) {

	console.error( 'usage: node scripts/validate_gltf.mjs FILE.glb [FILE ...]' );
	process.exit( 2 );

}

const results = [];
let failed = false;
for ( const file of files ) {

	try {

		const bytes = new Uint8Array( await readFile( file ) );
		const report = await validator.validateBytes( bytes, {
			uri: file,
			maxIssues: 0,
			writeTimestamp: false,
		} );
		const issues = report.issues;
		const serious = issues.messages
			.filter( ( m ) => m.severity <= 1 )
			.map( ( { code, message, pointer, severity } ) => ( {
				severity: severity === 0 ? 'error' : 'warning',
				code,
				message,
				pointer,
			} ) );
		results.push( {
			file,
			errors: issues.numErrors,
			warnings: issues.numWarnings,
			infos: issues.numInfos,
			hints: issues.numHints,
			messages: serious,
		} );
		if ( issues.numErrors > 0 || issues.numWarnings > 0 ) failed = true;

	} catch ( error ) {

		results.push( { file, failure: String( error ) } );
		failed = true;

	}

}

console.log( JSON.stringify( { validator: validator.version(), ok: ! failed, files: results }, null, 2 ) );
process.exit( failed ? 1 : 0 );
