"""The operator's page over HTTP (aiohttp), in a thread of its own beside the ROS executor.

`GET /` is one static, self-contained page (no external resource) whose inline script fetches
`GET /api/status` at once and then every second and renders it: the page updates without a
reload, and everything it shows came through the JSON API.
"""
from __future__ import annotations

import asyncio
import ipaddress
import os
import threading
from typing import Any, Callable

from aiohttp import web

POLL_PERIOD_MS = 1000

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ABA coach status</title>
<style>
body{font-family:sans-serif;margin:1em 2em;color:#222}
h1{font-size:1.4em;margin:.2em 0} h2{font-size:1.1em;margin:1em 0 .3em}
table{border-collapse:collapse} td,th{padding:.2em .7em;border-bottom:1px solid #ddd;text-align:left}
.lvl{display:inline-block;min-width:4.5em;text-align:center;color:#fff;border-radius:3px;padding:0 .3em}
.OK{background:#2e7d32}.WARN{background:#ef8f00}.ERROR{background:#c62828}.STALE{background:#757575}
tr.OK td{background:#e8f5e9}tr.WARN td{background:#fff3e0}tr.ERROR td{background:#ffebee}tr.STALE td{background:#f0f0f0}
#coach{font-size:1.3em;padding:.4em;margin:.4em 0} .grid{display:flex;gap:3em;flex-wrap:wrap}
.meta{color:#666;font-size:.9em}
</style></head><body>
<h1>ABA measurement coach &mdash; run <span id="run_id"></span></h1>
<div id="coach" class="lvl STALE">waiting for /api/status</div>
<div class="grid">
<div><h2>Sensors and nodes</h2><table id="sensors"></table></div>
<div><h2>GPS</h2><table id="gps"></table><h2>Recording</h2><table id="recording"></table></div>
</div>
<h2>Last assessments (newest first, <span id="n_assessments">0</span> in this run)</h2>
<table id="assessments"><thead><tr><th>time (UTC)</th><th>crossing</th><th>direction</th><th>wheel</th>
<th>channel</th><th>km/h</th><th>level</th><th>verdict</th></tr></thead><tbody></tbody></table>
<h2>Last crossing verdicts (every wheel of a pass combined)</h2>
<table id="crossings"><thead><tr><th>time (UTC)</th><th>crossing</th><th>direction</th><th>verdict</th>
<th>confidence</th><th>wheels</th><th>level</th><th>message</th></tr></thead><tbody></tbody></table>
<p class="meta">updated <span id="updated"></span> &middot; <a href="/api/status">/api/status</a></p>
<script>
const POLL_MS = POLL_PERIOD_MS;
function esc(v){return v===null||v===undefined?'&ndash;':String(v).replace(/[&<>"]/g,c=>({'&':'&amp;','<':'&lt;','>':'&gt;','"':'&quot;'}[c]));}
function lvl(l){return '<span class="lvl '+esc(l)+'">'+esc(l)+'</span>';}
function rows(pairs){return pairs.map(p=>'<tr><th>'+esc(p[0])+'</th><td>'+p[1]+'</td></tr>').join('');}
function num(v,d){return v===null||v===undefined?'&ndash;':Number(v).toFixed(d);}
function render(s){
  document.getElementById('run_id').textContent=s.run_id||'(unknown)';
  const c=document.getElementById('coach'); c.className='lvl '+s.coach_level;
  c.innerHTML='coach: '+esc(s.coach_level)+' &mdash; '+esc(s.coach_message);
  document.getElementById('sensors').innerHTML=s.sensors.length?s.sensors.map(x=>'<tr class="'+esc(x.level)+'"><td>'+
    esc(x.name)+'</td><td>'+lvl(x.level)+'</td><td>'+esc(x.message)+'</td></tr>').join(''):'<tr><td>no node or sensor reported yet</td></tr>';
  const g=s.gps;
  document.getElementById('gps').innerHTML=rows([['state',lvl(g.level)+' '+esc(g.status)],
    ['position',g.fixed?num(g.latitude_deg,6)+', '+num(g.longitude_deg,6):'&ndash;'],
    ['sigma (horizontal)',g.horizontal_sigma_m===null||g.horizontal_sigma_m===undefined?'&ndash;':num(g.horizontal_sigma_m,2)+' m'],
    ['last message',esc(g.stamp_utc)]]);
  const r=s.recording;
  document.getElementById('recording').innerHTML=r?rows([['state',lvl(r.level)+' '+esc(r.message)],['path',esc(r.path)],
    ['size',num(r.file_mb,1)+' MB'],['messages',esc(r.written)],['dropped',esc(r.dropped)],
    ['disk free',num(s.disk_free_gb,1)+' GB']]):rows([['state',lvl('STALE')+' no recorder status'],['disk free',num(s.disk_free_gb,1)+' GB']]);
  document.getElementById('n_assessments').textContent=s.assessments_total;
  document.querySelector('#assessments tbody').innerHTML=s.last_assessments.map(a=>'<tr class="assessment '+esc(a.level)+'"><td>'+
    esc(a.time_utc)+'</td><td>'+esc(a.crossing_id)+'</td><td>'+esc(a.direction)+'</td><td>'+esc(a.wheel)+'</td><td>'+
    esc(a.channel_name)+'</td><td>'+num(a.speed_kmh,1)+'</td><td>'+lvl(a.level)+'</td><td>'+esc(a.message)+'</td></tr>').join('');
  document.querySelector('#crossings tbody').innerHTML=s.last_crossings.map(c=>'<tr class="crossing '+esc(c.level)+'"><td>'+
    esc(c.time_utc)+'</td><td>'+esc(c.crossing_id)+'</td><td>'+esc(c.direction)+'</td><td>'+esc(c.verdict)+'</td><td>'+
    num(c.confidence,3)+'</td><td>'+esc(c.passages)+'/'+esc(c.wheels)+'</td><td>'+lvl(c.level)+'</td><td>'+esc(c.message)+'</td></tr>').join('');
  document.getElementById('updated').textContent=s.updated_utc;
}
async function poll(){
  try{const resp=await fetch('/api/status',{cache:'no-store'}); if(resp.ok) render(await resp.json());}
  catch(e){const c=document.getElementById('coach'); c.className='lvl STALE'; c.textContent='status page: '+e;}
  setTimeout(poll,POLL_MS);
}
poll();
</script></body></html>
""".replace('POLL_PERIOD_MS', str(POLL_PERIOD_MS))  # noqa: E501 -- inline JavaScript served as-is; wrapping would change the page


def check_bind(bind: str) -> bool:
    try:
        ipaddress.ip_address(bind)
    except ValueError:
        return False
    return True


class StatusServer:
    """Serves `snapshot()` (called in the server's thread: it must be thread-safe) on bind:port."""

    def __init__(self, snapshot: Callable[[], dict[str, Any]], bind: str = '127.0.0.1', port: int = 8080) -> None:
        self._snapshot = snapshot
        self.bind, self.port = bind, port
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name='aba-status-http', daemon=True)
        self._runner: web.AppRunner | None = None

    @property
    def url(self) -> str:
        host = f'[{self.bind}]' if ':' in self.bind else self.bind
        return f'http://{host}:{self.port}/'

    def start(self) -> None:
        """Listen, or raise OSError with one line (e.g. the port is in use)."""
        self._thread.start()
        try:
            asyncio.run_coroutine_threadsafe(self._start(), self._loop).result(timeout=30)
        except OSError as exc:
            self.stop()
            why = os.strerror(exc.errno) if exc.errno else str(exc)
            raise OSError(f'cannot listen on {self.bind}:{self.port}: {why}') from None

    async def _start(self) -> None:
        app = web.Application()
        app.router.add_get('/', self._page)
        app.router.add_get('/api/status', self._api)
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.bind, self.port, reuse_address=False)
        try:
            await site.start()
        except OSError:
            await self._runner.cleanup()
            self._runner = None
            raise
        if self.port == 0:   # the port the system chose
            self.port = self._runner.addresses[0][1]

    async def _page(self, _request: web.Request) -> web.Response:
        return web.Response(text=PAGE, content_type='text/html')

    async def _api(self, _request: web.Request) -> web.Response:
        return web.json_response(self._snapshot(), headers={'Cache-Control': 'no-store'})

    def stop(self) -> None:
        if self._runner is not None:
            asyncio.run_coroutine_threadsafe(self._runner.cleanup(), self._loop).result(timeout=10)
            self._runner = None
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(timeout=10)
