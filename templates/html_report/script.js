function clip(s){var o=s.parentNode.querySelector('img.over');o.style.clipPath='inset(0 '+(100-s.value)+'% 0 0)';}
var sliders=Array.prototype.slice.call(document.querySelectorAll('input.slider'));
sliders.forEach(function(s){s.addEventListener('input',function(){clip(s);});clip(s);});
function filter(v){document.body.classList.toggle('failing-only',v==='failing');}
document.querySelectorAll('input[name=filter]').forEach(function(r){r.addEventListener('change',function(){filter(r.value);});});
if(location.hash==='#failing'){document.querySelector('input[value=failing]').checked=true;filter('failing');}
function selftest(){
  var imgs=Array.prototype.slice.call(document.images);
  var loaded=imgs.filter(function(i){return i.complete&&i.naturalWidth>0;}).length;
  var moved=sliders.filter(function(s){
    var o=s.parentNode.querySelector('img.over');
    s.value=20;s.dispatchEvent(new Event('input'));var a=getComputedStyle(o).clipPath;
    s.value=90;s.dispatchEvent(new Event('input'));var b=getComputedStyle(o).clipPath;
    s.value=50;s.dispatchEvent(new Event('input'));
    return a!==b&&a.indexOf('80%')>=0&&b.indexOf('10%')>=0;}).length;
  var cards=Array.prototype.slice.call(document.querySelectorAll('.card'));
  var failing=cards.filter(function(c){return c.classList.contains('failing');}).length;
  filter('failing');
  var shown=cards.filter(function(c){return getComputedStyle(c).display!=='none';}).length;
  filter('all');
  var p=document.createElement('pre');p.id='selftest';
  p.textContent='images '+loaded+'/'+imgs.length+(loaded===imgs.length?' ok':' FAIL')+
    '; sliders '+moved+'/'+sliders.length+(moved===sliders.length?' ok':' FAIL')+
    '; filter '+shown+'/'+cards.length+(shown===failing?' ok':' FAIL');
  document.body.insertBefore(p,document.body.firstChild);
}
if(location.search.indexOf('selftest')>=0){window.addEventListener('load',selftest);}
