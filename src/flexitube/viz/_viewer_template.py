# ruff: noqa: E501  (inline JavaScript, kept compact)
"""HTML/CSS/JavaScript of the self-contained viewer (:mod:`flexitube.viz.viewer`).

``__TITLE__`` and ``__DATA__`` (the JSON payload of :func:`~flexitube.viz.viewer.viewer_data`)
are substituted; nothing is loaded from the network.
"""

TEMPLATE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>__TITLE__ — flexitube viewer</title>
<style>
 html,body{margin:0;height:100%;background:#f4f4f2;font:14px system-ui,sans-serif;color:#222}
 #wrap{display:flex;flex-direction:column;height:100%}
 #bar{display:flex;gap:.6em;align-items:center;padding:.4em .8em;background:#fff;
      border-bottom:1px solid #ddd;flex-wrap:wrap}
 #bar h1{font-size:15px;margin:0 .6em 0 0}
 #slider{flex:1;min-width:120px}
 #view{flex:1;position:relative}
 canvas{position:absolute;inset:0;width:100%;height:100%;cursor:grab}
 #info{position:absolute;left:.8em;bottom:.6em;font-size:12px;color:#555;
       background:rgba(255,255,255,.8);padding:.2em .5em;border-radius:4px}
 button,select{font:inherit}
</style></head>
<body><div id="wrap">
<div id="bar"><h1 id="title"></h1>
 <button id="play" title="play / pause (space)">&#9654;</button>
 <input id="slider" type="range" min="0" value="0" step="1" aria-label="time">
 <span id="time" style="min-width:8em"></span>
 <label>speed <select id="speed"><option>0.25</option><option>0.5</option>
  <option selected>1</option><option>2</option><option>4</option></select></label>
</div>
<div id="view"><canvas id="c"></canvas>
 <div id="info"><span id="summary"></span><br><span id="grid"></span> · drag: rotate · wheel: zoom · double click: reset</div></div>
</div>
<script>
"use strict";
const D = __DATA__;
function f32(b64){const s=atob(b64),u=new Uint8Array(s.length);
  for(let i=0;i<s.length;i++)u[i]=s.charCodeAt(i);return new Float32Array(u.buffer);}
const P=f32(D.positions), R=f32(D.radius), N=D.n_nodes, F=D.n_frames, T=D.times;
document.getElementById("title").textContent=D.title;
document.getElementById("grid").textContent=D.grid_label+" (floor squares)";
document.getElementById("summary").textContent=(D.summary||"")+(D.status&&D.status!=="completed"?" ["+D.status+"]":"");
// scene centre and size from all frames
let lo=[1e30,1e30,1e30], hi=[-1e30,-1e30,-1e30];
for(let i=0;i<P.length;i+=3)for(let k=0;k<3;k++){lo[k]=Math.min(lo[k],P[i+k]);hi[k]=Math.max(hi[k],P[i+k]);}
const C=[0,1,2].map(k=>(lo[k]+hi[k])/2);
const S=Math.max(hi[0]-lo[0],hi[1]-lo[1],hi[2]-lo[2],1e-9);
const cam={yaw:-0.6,pitch:0.45,zoom:1.0};
const cv=document.getElementById("c"), g=cv.getContext("2d");
const slider=document.getElementById("slider"); slider.max=F-1;
let frame=0, playing=false, last=null;
function rot(p){ // world -> camera (z towards the viewer); z-up world
  const x=p[0]-C[0], y=p[1]-C[1], z=p[2]-C[2];
  const cy=Math.cos(cam.yaw), sy=Math.sin(cam.yaw), cp=Math.cos(cam.pitch), sp=Math.sin(cam.pitch);
  const x1=cy*x-sy*y, y1=sy*x+cy*y;           // about z
  return [x1, cp*z - sp*y1, sp*z + cp*y1];     // about the screen x axis
}
function shade(rgb,f){return "rgb("+rgb.map(v=>Math.max(0,Math.min(255,Math.round(v*f)))).join(",")+")";}
const BODY=D.colour.match(/\d+/g).map(Number);
function draw(){
  const w=cv.clientWidth, h=cv.clientHeight, dpr=window.devicePixelRatio||1;
  if(cv.width!==Math.round(w*dpr)||cv.height!==Math.round(h*dpr)){cv.width=Math.round(w*dpr);cv.height=Math.round(h*dpr);}
  g.setTransform(dpr,0,0,dpr,0,0); g.clearRect(0,0,w,h);
  const scale=0.8*Math.min(w,h)/S*cam.zoom, dist=2.5*S;
  const proj=p=>{const q=rot(p), k=dist/(dist-q[2]); return [w/2+scale*k*q[0], h/2-scale*k*q[1], q[2], k];};
  // floor grid through the lowest point, lines at multiples of D.grid_step (m, stated in the info box)
  g.lineWidth=1; g.strokeStyle="#d8d8d4";
  const st=D.grid_step, zf=lo[2];
  const x0=Math.floor((C[0]-S/2)/st)*st, x1=Math.ceil((C[0]+S/2)/st)*st, y0=Math.floor((C[1]-S/2)/st)*st, y1=Math.ceil((C[1]+S/2)/st)*st;
  for(let i=0;x0+i*st<=x1+1e-9*st;i++){const a=x0+i*st;
    const p=proj([a,y0,zf]), q=proj([a,y1,zf]); g.beginPath();g.moveTo(p[0],p[1]);g.lineTo(q[0],q[1]);g.stroke();}
  for(let i=0;y0+i*st<=y1+1e-9*st;i++){const a=y0+i*st;
    const p=proj([x0,a,zf]), q=proj([x1,a,zf]); g.beginPath();g.moveTo(p[0],p[1]);g.lineTo(q[0],q[1]);g.stroke();}
  const base=frame*N*3, pts=[];
  for(let i=0;i<N;i++)pts.push(proj([P[base+3*i],P[base+3*i+1],P[base+3*i+2]]));
  const segs=[]; const M=D.closed?N:N-1;
  for(let i=0;i<M;i++){const j=(i+1)%N; segs.push([i,j,(pts[i][2]+pts[j][2])/2]);}
  segs.sort((a,b)=>a[2]-b[2]);   // painter's algorithm: far segments first
  g.lineCap="round";
  for(const [i,j] of segs){
    const a=pts[i], b=pts[j], r=(R[frame*N+i]+R[frame*N+j])/2, k=(a[3]+b[3])/2;
    const wpx=Math.max(2, 2*r*scale*k);
    // outline with butt caps (no dark seam across the joints), body and highlight round
    g.lineCap="butt"; g.strokeStyle=shade(BODY,0.55); g.lineWidth=wpx+2; g.beginPath(); g.moveTo(a[0],a[1]); g.lineTo(b[0],b[1]); g.stroke();
    g.lineCap="round"; g.strokeStyle=D.colour; g.lineWidth=wpx; g.beginPath(); g.moveTo(a[0],a[1]); g.lineTo(b[0],b[1]); g.stroke();
    g.strokeStyle=shade(BODY,1.35); g.lineWidth=wpx*0.3; const o=-0.22*wpx;
    g.beginPath(); g.moveTo(a[0],a[1]+o); g.lineTo(b[0],b[1]+o); g.stroke();
  }
  if(D.clamped){const a=pts[0]; g.fillStyle="#555"; g.fillRect(a[0]-6,a[1]-10,12,20);}
  // axis triad
  const o=[46,h-46];
  [["x","#c33",[1,0,0]],["y","#3a3",[0,1,0]],["z","#33c",[0,0,1]]].forEach(([l,c,e])=>{
    const q=rot([C[0]+e[0],C[1]+e[1],C[2]+e[2]]); g.strokeStyle=c; g.fillStyle=c; g.lineWidth=2;
    g.beginPath(); g.moveTo(o[0],o[1]); g.lineTo(o[0]+28*q[0],o[1]-28*q[1]); g.stroke();
    g.fillText(l,o[0]+34*q[0]-3,o[1]-34*q[1]+4);});
  document.getElementById("time").textContent="t = "+T[frame].toFixed(D.time_decimals)+" s";
  slider.value=frame;
}
function tick(now){
  if(!playing){last=null;return;}
  if(last!==null){
    const speed=parseFloat(document.getElementById("speed").value);
    const dt=(now-last)/1000*speed, tt=T[frame]+dt, span=T[F-1]-T[0];
    let f=frame; while(f<F-1&&T[f+1]<=tt)f++;
    if(f===frame&&frame===F-1){f=0;} frame=f;
    if(span<=0)frame=(frame+1)%F;
  }
  last=now; draw(); requestAnimationFrame(tick);
}
const playBtn=document.getElementById("play");
function setPlaying(p){playing=p; playBtn.innerHTML=p?"&#10074;&#10074;":"&#9654;"; if(p)requestAnimationFrame(tick);}
playBtn.onclick=()=>setPlaying(!playing);
slider.oninput=()=>{frame=parseInt(slider.value);draw();};
let drag=null;
cv.onmousedown=e=>{drag=[e.clientX,e.clientY,cam.yaw,cam.pitch];cv.style.cursor="grabbing";};
window.onmouseup=()=>{drag=null;cv.style.cursor="grab";};
window.onmousemove=e=>{if(!drag)return; cam.yaw=drag[2]+(e.clientX-drag[0])*0.01;
  cam.pitch=Math.max(-1.55,Math.min(1.55,drag[3]+(e.clientY-drag[1])*0.01)); draw();};
cv.onwheel=e=>{e.preventDefault(); cam.zoom*=Math.exp(-e.deltaY*0.001); draw();};
cv.ondblclick=()=>{cam.yaw=-0.6;cam.pitch=0.45;cam.zoom=1;draw();};
window.onkeydown=e=>{if(e.key===" "){e.preventDefault();setPlaying(!playing);}
  if(e.key==="ArrowRight"){frame=Math.min(F-1,frame+1);draw();}
  if(e.key==="ArrowLeft"){frame=Math.max(0,frame-1);draw();}};
window.onresize=draw;
// the address may pick the view: view.html#frame=0&yaw=-0.6&pitch=0.45&zoom=1&play=1
const H=new URLSearchParams(location.hash.slice(1));
frame=H.has("frame")?Math.max(0,Math.min(F-1,parseInt(H.get("frame"))||0)):F-1;
for(const k of ["yaw","pitch","zoom"])if(H.has(k)&&isFinite(parseFloat(H.get(k))))cam[k]=parseFloat(H.get(k));
draw();
if(H.get("play")==="1")setPlaying(true);
</script></body></html>
"""
