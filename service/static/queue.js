// RequestQueue: single-flight requests with a latest-wins slot.
//
// While one job runs, newer jobs overwrite one pending job, run when the first returns.
// So results arrive in request order, an out-of-date one can never replace a newer
// one, and a dragged slider cannot flood the server. A job whose `id` equals the last
// one run is skipped; `reset` starts a new generation (a new recipe, say), dropping
// the pending job, so a caller can tell a late result from an old generation.

export class RequestQueue {

	/**
	 * @param {object} options
	 * @param {(job: object) => Promise<string>} options.run does the job; resolves with its outcome
	 * @param {(error: Error, job: object) => string} options.onError the outcome of a failed job
	 * @param {(error: Error) => boolean} [options.isFinal] true when sending the same job
	 *   again would fail the same way (it is then skipped like a repeat)
	 * @param {() => void} [options.onBusy] a job starts, or a delayed one is waiting
	 * @param {(outcome: string) => void} [options.onIdle] nothing runs or waits any more
	 * @param {number} [options.delayMs] how long `later` waits
	 */
	constructor( { run, onError, isFinal = () => false, onBusy = () => {}, onIdle = () => {}, delayMs = 150 } ) {

		Object.assign( this, { run, onError, isFinal, onBusy, onIdle, delayMs } );
		this.generation = 0;
		this.outcome = 'ready'; // of the last job run
		this._pending = null;
		this._running = false;
		this._lastId = null;
		this._timer = null;

	}

	/** Run `job` ({id, ...}) once the running job, if any, returns; it replaces a pending one. */
	send( job ) {

		clearTimeout( this._timer );
		this._timer = null;
		this._pending = { ...job, generation: this.generation };
		if ( ! this._running ) this._pump();

	}

	/**
	 * Send `makeJob()` in `delayMs`, counted from the first call of a burst, so that a
	 * long drag still sends as it goes; the job is made when it is sent (the newest state).
	 */
	later( makeJob ) {

		this.onBusy();
		this._timer ??= setTimeout( () => {

			this._timer = null;
			this.send( makeJob() );

		}, this.delayMs );

	}

	/** Start a new generation: drop the waiting jobs and forget the last one run. */
	reset() {

		this.generation += 1;
		clearTimeout( this._timer );
		this._timer = null;
		this._pending = null;
		this._lastId = null;

	}

	/** Whether `job` (as `run` got it) belongs to the current generation. */
	isCurrent( job ) {

		return job.generation === this.generation;

	}

	async _pump() {

		while ( this._pending ) {

			const job = this._pending;
			this._pending = null;
			if ( job.id === this._lastId ) continue;
			this._lastId = job.id;
			this._running = true;
			this.onBusy();
			try {

				this.outcome = await this.run( job );

			} catch ( error ) {

				if ( ! this.isFinal( error ) ) this._lastId = null; // worth sending again
				this.outcome = this.onError( error, job );

			}
			this._running = false;

		}
		if ( ! this._timer ) this.onIdle( this.outcome ); // else a delayed job is still to come

	}

}
